"""Browser playback of gaits with meshcat (sits on top of the data flow; nothing below imports it).

A walk (a :class:`~gaitlab.synthesis.walk.Synthesis` or a :class:`~gaitlab.trajectory.Trajectory`)
becomes world placements of every link (:func:`frames_world`), then a meshcat scene: the
chain's box and cylinder visuals, the floor, loads drawn as spheres where their point masses
are, an optional ground-reaction arrow and an optional second gait as a translucent ghost or
side by side. The motion is a ``meshcat.animation.Animation`` keyed at every frame of the walk
at its own rate, so meshcat's time controls play it. :func:`play` sends the scene to a live
meshcat server on the loopback interface; :func:`export_html` writes it as one self-contained
HTML file that plays offline. This is the only package that imports meshcat.

* :mod:`~gaitlab.viewer.world`: the walk's link placements in the world (no meshcat).
* :mod:`~gaitlab.viewer.scene`: those placements drawn and animated as meshcat commands.
* :mod:`~gaitlab.viewer.export`: the commands as one offline HTML page.
* :mod:`~gaitlab.viewer.live`: the commands sent to a loopback meshcat server.

meshcat is imported on first use (:mod:`gaitlab.viewer.base`), so importing this works
without it.
"""

from gaitlab.viewer.base import ViewerError
from gaitlab.viewer.export import export_html
from gaitlab.viewer.live import Viewer, play

# the drawing constants are public but, as ever, not in __all__ (``import *`` leaves them out)
from gaitlab.viewer.scene import GRF_SCALE_M_PER_N as GRF_SCALE_M_PER_N
from gaitlab.viewer.scene import SIDE_BY_SIDE_M as SIDE_BY_SIDE_M
from gaitlab.viewer.world import accumulated_pivots, frames_world

__all__ = ["Viewer", "ViewerError", "accumulated_pivots", "export_html", "frames_world", "play"]
