"""The viewer's error and its one door to meshcat (below world, scene, export and live).

Every other viewer module reaches meshcat through :func:`import_meshcat`, so ``import gaitlab`` and
``import gaitlab.viewer`` work without it and only drawing a scene asks for it, with the
``pip install`` hint in the error. This is the only place in gaitlab that imports meshcat.
"""

from __future__ import annotations

import warnings
from functools import cache
from typing import Any

from gaitlab.errors import ViewerError


@cache
def import_meshcat() -> Any:
    """meshcat, imported on first use (an optional part: ``pip install meshcat``)."""
    try:
        with warnings.catch_warnings():
            # meshcat 0.3.2 imports pyzmq's deprecated zmq.eventloop.ioloop; nothing of ours
            warnings.simplefilter("ignore", DeprecationWarning)
            import meshcat
            import meshcat.animation
            import meshcat.geometry
            import meshcat.visualizer
    except ImportError as exc:
        raise ViewerError(f"the viewer needs meshcat: pip install meshcat ({exc})") from exc
    return meshcat
