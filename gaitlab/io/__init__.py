"""File formats: readers return gaitlab value types, writers write atomically.

Recordings (markers, joint positions, force plates, events) come from
:func:`read_recording`, which dispatches by extension to the readers of C3D, TRC, position
and video CSVs, Winter's table and the BTS, Codamotion and Motion Analysis binary formats
(docs/readers.md); :func:`read_force_plates` reads
``.forces`` and OpenSim ground-reaction files; gaitlab's own angle/torque tables are
:func:`read_angles_csv` and :func:`write_table_csv`.
"""

from gaitlab.io.anc import AnalogChannels, read_anc
from gaitlab.io.c3d import read_c3d
from gaitlab.io.forces import read_forces
from gaitlab.io.mdf import read_mdf
from gaitlab.io.opensim import OpenSimTable, read_grf_mot, read_opensim_table
from gaitlab.io.positions import read_positions_csv
from gaitlab.io.read import read_force_plates, read_recording
from gaitlab.io.tables import read_angles_csv, read_table_csv, write_table_csv
from gaitlab.io.tdf import read_tdf
from gaitlab.io.trb import read_trb
from gaitlab.io.trc import read_trc
from gaitlab.io.video import read_video_csv, read_winter_table

__all__ = [
    "AnalogChannels",
    "OpenSimTable",
    "read_anc",
    "read_angles_csv",
    "read_c3d",
    "read_force_plates",
    "read_forces",
    "read_grf_mot",
    "read_mdf",
    "read_opensim_table",
    "read_positions_csv",
    "read_recording",
    "read_table_csv",
    "read_tdf",
    "read_trb",
    "read_trc",
    "read_video_csv",
    "read_winter_table",
    "write_table_csv",
]
