"""gaitlab: simulate and analyse human walking with a sagittal-plane rigid-body model.

Data flow: segment tables → :class:`Body` → generated URDF → Pinocchio :class:`GaitModel` →
:class:`Trajectory` of public joint angles → :func:`inverse_dynamics`.

>>> import gaitlab
>>> model = gaitlab.GaitModel.from_body(gaitlab.build_body(75.0, 1.75))
>>> result = gaitlab.inverse_dynamics(model, gaitlab.normal_gait())
>>> result.torques_nm.shape[1] == len(gaitlab.JOINTS)
True
"""

from gaitlab import loads
from gaitlab.body.anthropometry import LINKS, Body, PointMass, Segment, build_body
from gaitlab.body.model import GaitModel, StanceModel
from gaitlab.body.segments import TABLES, SegmentTable, get_table
from gaitlab.body.urdf import urdf_string, write_urdf
from gaitlab.dynamics.differentiate import Smoothing, derivatives
from gaitlab.dynamics.forward import SimulationDiverged
from gaitlab.dynamics.inverse import (
    InverseDynamics,
    dynamics_terms,
    forward_accelerations,
    inverse_dynamics,
    rnea_frames,
)
from gaitlab.errors import (
    AnthropometryError,
    FormatError,
    GaitlabError,
    JointNotFound,
    ModelError,
    ShapeError,
    TrajectoryError,
)
from gaitlab.io import read_angles_csv, write_table_csv
from gaitlab.io.recording import Event, ForcePlate, Recording
from gaitlab.joints import JOINTS, STANCES, joint_index
from gaitlab.synthesis.normal_gait import normal_gait
from gaitlab.synthesis.reference import ReferenceGait
from gaitlab.synthesis.tracking import Tracking
from gaitlab.synthesis.walk import Synthesis, synthesize
from gaitlab.trajectory import Trajectory

__version__ = "0.1.0"

__all__ = [
    "JOINTS",
    "LINKS",
    "STANCES",
    "TABLES",
    "AnthropometryError",
    "Body",
    "build_body",
    "derivatives",
    "dynamics_terms",
    "Event",
    "ForcePlate",
    "FormatError",
    "forward_accelerations",
    "GaitlabError",
    "GaitModel",
    "get_table",
    "inverse_dynamics",
    "InverseDynamics",
    "joint_index",
    "JointNotFound",
    "loads",
    "ModelError",
    "normal_gait",
    "PointMass",
    "read_angles_csv",
    "Recording",
    "ReferenceGait",
    "rnea_frames",
    "Segment",
    "SegmentTable",
    "ShapeError",
    "SimulationDiverged",
    "Smoothing",
    "StanceModel",
    "Synthesis",
    "synthesize",
    "Tracking",
    "Trajectory",
    "TrajectoryError",
    "urdf_string",
    "write_table_csv",
    "write_urdf",
]
