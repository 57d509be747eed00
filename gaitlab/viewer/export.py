"""A walk as one self-contained HTML page that plays offline (meshcat commands → **page**).

:func:`export_html` takes the walk's scene from :func:`~gaitlab.viewer.scene.build_scene` and writes
it, with meshcat's viewer script inlined and the commands embedded as base64 msgpack, to one
file written atomically. Nothing on the page is fetched from anywhere.
"""

from __future__ import annotations

import base64
import html
import json
import os
from pathlib import Path
from typing import Any

from gaitlab.body.anthropometry import Body
from gaitlab.files import write_atomic
from gaitlab.synthesis.walk import Synthesis
from gaitlab.trajectory import Trajectory
from gaitlab.viewer.base import ViewerError, import_meshcat
from gaitlab.viewer.scene import build_scene
from gaitlab.viewer.world import Walk, walks_of


def export_html(
    trajectory_or_synthesis: Trajectory | Synthesis,
    path: str | os.PathLike[str],
    body: Body | None = None,
    *,
    compare: Trajectory | Synthesis | None = None,
    compare_body: Body | None = None,
    ghost: bool = True,
    grf: tuple[Any, Any] | None = None,
    follow: bool = True,
    loop: bool = True,
) -> Path:
    """Write the animated scene as one HTML file that plays offline (meshcat's JS inlined).

    Args:
        trajectory_or_synthesis: the walk; a :class:`Synthesis` brings its pivots, a
            :class:`Trajectory`'s are accumulated at its stance switches.
        path: the ``.html`` file, written atomically (temporary file, then rename).
        body: the body the walk was made with (default 75 kg, 1.75 m); a condition named in
            the walk's ``metadata['spec']`` (synthesized walks) is applied to it, so a backpack
            or thigh load is drawn. Pass the unloaded body, as to :func:`~gaitlab.synthesis.walk.synthesize`.
        compare: a second walk, drawn as a translucent ghost (``ghost=True``) or beside the
            first, offset by :data:`~gaitlab.viewer.SIDE_BY_SIDE_M` in y; ``compare_body`` (default ``body``).
        grf: ``(force_n, cop_m)``, each (T, 2) world (x, z): ground-reaction force [N] and
            centre of pressure [m] per frame of the walk, drawn as an arrow.
        follow: the camera follows the walker; loop: play again and again.

    Returns:
        The path written. The animation has one key per frame at the walk's rate and starts
        playing on load.
    """
    walk, other = walks_of(trajectory_or_synthesis, body, compare, compare_body)
    commands = build_scene(walk, other, ghost=ghost, grf=grf, follow=follow, loop=loop)
    text = _html(commands, _caption(walk, other, ghost))
    path = write_atomic(path, text)
    return path


def _caption(walk: Walk, other: Walk | None, ghost: bool) -> str:
    text = f"gaitlab: {walk.name}, {walk.n_frames} frames at {walk.rate_hz:g} Hz"
    if other is not None:
        how = "translucent ghost" if ghost else "side by side"
        text += f"; {other.name} ({how}), {other.n_frames} frames at {other.rate_hz:g} Hz"
    return text


def _html(commands: list[dict[str, Any]], caption: str) -> str:
    """The page: meshcat's viewer script inline, then the commands decoded and run in order.

    meshcat's own ``static_html`` needs a running server and replays each command through an
    asynchronous ``fetch`` of a data URL, animation first; here they run synchronously, in the
    order they were made, with nothing fetched.
    """
    mc = import_meshcat()
    import umsgpack  # meshcat's own dependency

    script = (Path(mc.__file__).parent / "viewer" / "dist" / "main.min.js").read_text(encoding="utf-8")
    if "</script" in script.lower():
        raise ViewerError("meshcat's main.min.js contains '</script' and cannot be inlined")
    # single-precision floats halve the file; 1e-7 relative is far below a pixel
    payload = json.dumps(
        [
            base64.b64encode(umsgpack.packb(c, force_float_precision="single")).decode("ascii")
            for c in commands
        ]
    )
    return _PAGE.format(title=html.escape(caption), script=script, commands=payload)


_PAGE = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#gaitlab-caption {{ position: absolute; left: 8px; top: 6px; font: 13px sans-serif; color: #fff;
  text-shadow: 0 0 3px #000; pointer-events: none; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="gaitlab-caption">{title}</div>
<script>
{script}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
for (const encoded of {commands}) {{
  const text = atob(encoded);
  const bytes = new Uint8Array(text.length);
  for (let i = 0; i < text.length; i++) bytes[i] = text.charCodeAt(i);
  viewer.handle_command_bytearray(bytes);
}}
</script>
</body>
</html>
"""
