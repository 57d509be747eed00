"""Walking conditions: loads on the body and changes to the replayed reference."""

from gaitlab.loads.backpack import Backpack
from gaitlab.loads.base import Condition, LoadError, Normal
from gaitlab.loads.limp import AntalgicLimp, StiffKnee
from gaitlab.loads.thigh import ThighLoad

__all__ = ["AntalgicLimp", "Backpack", "Condition", "LoadError", "Normal", "StiffKnee", "ThighLoad"]
