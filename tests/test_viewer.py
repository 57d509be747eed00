"""Viewer: world frames, the exported scene decoded, a live loopback server, and a real browser.

The browser tests run headless Chromium on the exported page served from 127.0.0.1 and
compare screenshots taken at two virtual times; they skip where Chromium is not installed.
"""

from __future__ import annotations

import base64
import functools
import http.server
import json
import os
import re
import shutil
import subprocess
import threading
from pathlib import Path

import numpy as np
import pytest

import gaitlab
from gaitlab import viewer
from gaitlab.body.chain import stance_chain
from gaitlab.errors import ShapeError, TrajectoryError
from gaitlab.loads import Backpack, ThighLoad
from gaitlab.synthesis.reference import ReferenceGait
from gaitlab.synthesis.stance_switch import world_link_positions
from gaitlab.synthesis.walk import Synthesis, synthesize

pytest.importorskip("meshcat", reason="the viewer needs meshcat (pip install meshcat)")
umsgpack = pytest.importorskip("umsgpack", reason="meshcat's msgpack codec is missing")

RATE_HZ = 100.0


@pytest.fixture(scope="module")
def walk4(body: gaitlab.Body, reference: ReferenceGait) -> Synthesis:
    return synthesize(body, reference, steps=4, rate_hz=RATE_HZ)


def _commands(page: Path) -> list[dict]:
    """The meshcat commands an exported page runs, decoded, in order."""
    text = page.read_text(encoding="utf-8")
    match = re.search(r"for \(const encoded of (\[.*?\])\)", text, re.S)
    assert match, "the page has no command list"
    return [umsgpack.unpackb(base64.b64decode(c)) for c in json.loads(match.group(1))]


def _clips(commands: list[dict]) -> dict[str, dict]:
    animations = [c for c in commands if c["type"] == "set_animation"]
    assert len(animations) == 1
    return {a["path"]: a["clip"] for a in animations[0]["animations"]}


def _track(clip: dict, name: str) -> np.ndarray:
    (track,) = [t for t in clip["tracks"] if t["name"] == "." + name]
    return np.array([k["value"] for k in track["keys"]])


# --- world frames -----------------------------------------------------------------------------


def test_frames_world_keeps_the_stance_foot_on_its_pivot(walk4: Synthesis, body: gaitlab.Body) -> None:
    model = gaitlab.GaitModel.from_body(body)
    frames = viewer.frames_world(model, walk4.time_s, walk4.stance, walk4.angles_rad, walk4.pivot_m)
    assert set(frames) == set(gaitlab.LINKS)
    assert all(m.shape == (walk4.time_s.size, 4, 4) for m in frames.values())
    for side in gaitlab.STANCES:
        rows = walk4.stance == side
        foot = frames[f"foot_{side[0]}"][rows]
        np.testing.assert_allclose(foot[:, [0, 2], 3], walk4.pivot_m[rows], atol=1e-12)
    trunk_x = frames["trunk"][:, 0, 3]
    assert trunk_x[-1] - trunk_x[0] > 1.8  # four steps of about 0.6 m


def test_frames_world_agrees_with_walker_centres_of_mass(walk4: Synthesis, body: gaitlab.Body) -> None:
    model = gaitlab.GaitModel.from_body(body)
    frames = viewer.frames_world(model, walk4.time_s, walk4.stance, walk4.angles_rad, walk4.pivot_m)
    coms = {
        s: {link.name: np.r_[link.com_m, 1.0] for link in stance_chain(body, s).links}
        for s in gaitlab.STANCES
    }
    for k in range(0, walk4.time_s.size, 17):
        side = str(walk4.stance[k])
        expected = world_link_positions(model[side], walk4.angles_rad[k], walk4.pivot_m[k])
        for link in gaitlab.LINKS:
            got = (frames[link][k] @ coms[side][link])[[0, 2]]
            np.testing.assert_allclose(got, expected[link], atol=1e-10, err_msg=f"{link} at frame {k}")


def test_accumulated_pivots_follow_the_synthesized_ones(walk4: Synthesis, body: gaitlab.Body) -> None:
    model = gaitlab.GaitModel.from_body(body)
    pivots = viewer.accumulated_pivots(model, walk4.stance, walk4.angles_rad)
    # estimated from the last frame before each switch, 10 ms before the walker's switch
    np.testing.assert_allclose(pivots, walk4.pivot_m, atol=0.01)


def test_frames_world_rejects_bad_shapes(body: gaitlab.Body) -> None:
    model = gaitlab.GaitModel.from_body(body)
    t, st = np.arange(5) / RATE_HZ, np.full(5, "right")
    with pytest.raises(
        ShapeError, match=re.escape("expected angles of shape (T, 11) with T = 5, got (5, 9)")
    ):
        viewer.frames_world(model, t, st, np.zeros((5, 9)), np.zeros((5, 2)))
    with pytest.raises(ShapeError, match=re.escape("expected pivot of shape (T, 2) with T = 5, got (5, 3)")):
        viewer.frames_world(model, t, st, np.zeros((5, 11)), np.zeros((5, 3)))
    with pytest.raises(ShapeError, match=re.escape("expected stance of shape (T,) with T = 5, got (4,)")):
        viewer.frames_world(model, t, st[:4], np.zeros((5, 11)), np.zeros((5, 2)))
    bad = st.copy()
    bad[3] = "both"
    with pytest.raises(TrajectoryError, match="got 'both' at frame 3"):
        viewer.frames_world(model, t, bad, np.zeros((5, 11)), np.zeros((5, 2)))


# --- the exported page ------------------------------------------------------------------------


@pytest.fixture(scope="module")
def page4(walk4: Synthesis, body: gaitlab.Body, tmp_path_factory: pytest.TempPathFactory) -> Path:
    return viewer.export_html(walk4, tmp_path_factory.mktemp("viewer") / "walk4.html", body)


def test_page_is_self_contained(page4: Path) -> None:
    text = page4.read_text(encoding="utf-8")
    assert not re.search(r"<script[^>]*\bsrc\s*=", text)
    assert not re.search(r"<link[^>]*\bhref\s*=", text)
    urls = set(re.findall(r"https?://[^\s\"'<>)]+", text))
    assert urls <= {"http://www.w3.org/1999/xhtml"}, urls  # an XML namespace in three.js, never fetched
    assert "MeshCat.Viewer" in text and len(text) > 800_000  # meshcat's ~850 kB script is inline


def test_animation_keys_every_frame_at_the_walk_rate(page4: Path, walk4: Synthesis) -> None:
    commands = _commands(page4)
    assert commands[-1]["type"] == "set_animation"
    assert commands[-1]["options"]["play"] is True  # starts on load
    clips = _clips(commands)
    n = walk4.time_s.size
    for link in gaitlab.LINKS:
        clip = clips[f"/meshcat/walker/{link}"]
        assert clip["fps"] == pytest.approx(RATE_HZ)
        for name in ("position", "quaternion"):
            (track,) = [t for t in clip["tracks"] if t["name"] == "." + name]
            times = np.array([k["time"] for k in track["keys"]])
            np.testing.assert_allclose(times, np.arange(n), atol=1e-6)
    # the camera follows: the scene slides back as far as the walker goes
    shift = _track(clips["/meshcat"], "position")
    assert shift[0, 0] - shift[-1, 0] > 1.2


def test_segments_do_not_jump_at_stance_switches(page4: Path, walk4: Synthesis) -> None:
    clips = _clips(_commands(page4))
    switches = np.flatnonzero(walk4.stance[1:] != walk4.stance[:-1]) + 1
    assert switches.size == 3
    for link in gaitlab.LINKS:
        position = _track(clips[f"/meshcat/walker/{link}"], "position")
        step = np.linalg.norm(np.diff(position, axis=0), axis=1)
        # a switch frame moves no more than the fastest ordinary frame of that segment
        assert step[switches - 1].max() <= 1.5 * np.delete(step, switches - 1).max() + 1e-3, link


def test_ten_step_walk_exports_small(body: gaitlab.Body, reference: ReferenceGait, tmp_path: Path) -> None:
    walk = synthesize(body, reference, steps=10, rate_hz=RATE_HZ)
    page = viewer.export_html(walk, tmp_path / "walk10.html", body)
    assert page.stat().st_size < 20e6  # about 1.5 MB
    clip = _clips(_commands(page))["/meshcat/walker/trunk"]
    assert len(clip["tracks"][0]["keys"]) == walk.time_s.size > 500  # every frame of about 5.5 s
    assert [p.name for p in tmp_path.iterdir()] == ["walk10.html"]  # no temporary file left


@pytest.mark.parametrize(
    ("condition", "link"), [(Backpack(mass_kg=15.0), "trunk"), (ThighLoad(mass_kg=4.0), "thigh_r")]
)
def test_loads_are_drawn_where_their_point_mass_is(
    condition, link: str, body: gaitlab.Body, reference: ReferenceGait, tmp_path: Path
) -> None:
    walk = synthesize(body, reference, condition, steps=1, rate_hz=RATE_HZ)
    commands = _commands(viewer.export_html(walk, tmp_path / "load.html", body))
    path = f"/meshcat/walker/{link}/load0"
    (obj,) = [c for c in commands if c["type"] == "set_object" and c["path"] == path]
    assert obj["object"]["geometries"][0]["type"] == "SphereGeometry"
    (move,) = [c for c in commands if c["type"] == "set_transform" and c["path"] == path]
    (mass,) = condition.apply(body).point_masses
    np.testing.assert_allclose(np.array(move["matrix"])[[12, 14]], mass.position_m, atol=1e-6)


def test_compare_as_ghost_or_side_by_side(
    walk4: Synthesis, body: gaitlab.Body, reference: ReferenceGait, tmp_path: Path
) -> None:
    loaded = synthesize(body, reference, Backpack(mass_kg=15.0), steps=2, rate_hz=RATE_HZ)
    for ghost, offset_y in ((True, 0.0), (False, viewer.SIDE_BY_SIDE_M)):
        commands = _commands(
            viewer.export_html(loaded, tmp_path / f"c{ghost}.html", body, compare=walk4, ghost=ghost)
        )
        materials = [
            c["object"]["materials"][0]
            for c in commands
            if c["type"] == "set_object" and c["path"].startswith("/meshcat/compare/")
        ]
        assert len(materials) >= len(gaitlab.LINKS)
        assert all((m["opacity"] < 1.0) == ghost for m in materials)
        (move,) = [c for c in commands if c["type"] == "set_transform" and c["path"] == "/meshcat/compare"]
        assert move["matrix"][13] == pytest.approx(offset_y)
        clips = _clips(commands)
        assert len(_track(clips["/meshcat/compare/trunk"], "position")) == walk4.time_s.size
        assert len(_track(clips["/meshcat/walker/trunk"], "position")) == loaded.time_s.size


def test_ground_reaction_arrow_scales_with_force(
    walk4: Synthesis, body: gaitlab.Body, tmp_path: Path
) -> None:
    n = walk4.time_s.size
    force = np.column_stack([np.zeros(n), np.linspace(100.0, 900.0, n)])
    cop = walk4.pivot_m.copy()
    commands = _commands(viewer.export_html(walk4, tmp_path / "grf.html", body, grf=(force, cop)))
    clip = _clips(commands)["/meshcat/grf"]
    np.testing.assert_allclose(_track(clip, "scale")[:, 1], force[:, 1] * viewer.GRF_SCALE_M_PER_N, rtol=1e-6)
    np.testing.assert_allclose(_track(clip, "position")[:, [0, 2]], cop, atol=1e-5)
    with pytest.raises(
        ShapeError, match=re.escape(f"expected grf force of shape (T, 2) with T = {n}, got (3, 2)")
    ):
        viewer.export_html(walk4, tmp_path / "bad.html", body, grf=(np.zeros((3, 2)), cop))


def test_rejects_what_it_cannot_draw(walk4: Synthesis, tmp_path: Path) -> None:
    with pytest.raises(
        viewer.ViewerError, match="expected the walk to be a Trajectory or a Synthesis, got ndarray"
    ):
        viewer.export_html(walk4.angles_rad, tmp_path / "x.html")
    odd = gaitlab.Trajectory(walk4.time_s, walk4.stance, walk4.angles_rad, {"spec": {"condition": "jetpack"}})
    with pytest.raises(viewer.ViewerError, match="condition 'jetpack', which gaitlab.loads does not define"):
        viewer.export_html(odd, tmp_path / "x.html")
    assert not list(tmp_path.iterdir())


def test_trajectory_without_pivots_is_walked_forward(
    walk4: Synthesis, body: gaitlab.Body, tmp_path: Path
) -> None:
    commands = _commands(viewer.export_html(walk4.trajectory(), tmp_path / "t.html", body))
    foot = _track(_clips(commands)["/meshcat/walker/foot_r"], "position")
    assert foot[-1, 0] - foot[0, 0] > 1.0


# --- a live server ----------------------------------------------------------------------------


def _listening_addresses(pid: int) -> list[str]:
    """Local addresses (hex, as in /proc/net/tcp*) of the TCP sockets ``pid`` listens on."""
    inodes = set()
    for fd in os.listdir(f"/proc/{pid}/fd"):
        try:
            target = os.readlink(f"/proc/{pid}/fd/{fd}")
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    out = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        if not os.path.exists(table):
            continue
        for line in Path(table).read_text().splitlines()[1:]:
            fields = line.split()
            if fields[3] == "0A" and fields[9] in inodes:  # 0A: LISTEN
                out.append(fields[1].split(":")[0])
    return out


def test_play_serves_on_loopback_only_and_stops(walk4: Synthesis, body: gaitlab.Body, tmp_path: Path) -> None:
    if not os.path.isdir("/proc/net"):
        pytest.skip("needs Linux /proc to list the server's sockets")
    with viewer.play(walk4, body) as live:
        assert live.url.startswith("http://127.0.0.1:")
        assert live.zmq_url.startswith("tcp://127.0.0.1:")
        assert live.n_frames == walk4.time_s.size and live.rate_hz == pytest.approx(RATE_HZ)
        pid = live.server_pid
        addresses = _listening_addresses(pid)
        assert len(addresses) >= 2, addresses  # zmq and the web server
        assert set(addresses) == {"0100007F"}, addresses  # 127.0.0.1, never 0.0.0.0
        if _chromium():
            shot = _screenshot(live.url, 1500, tmp_path)
            _assert_scene(shot)
    assert not os.path.exists(f"/proc/{pid}") or "zombie" in Path(f"/proc/{pid}/status").read_text()


# --- a real browser ---------------------------------------------------------------------------


def _chromium() -> str | None:
    return shutil.which("chromium") or (
        "/usr/bin/chromium" if os.access("/usr/bin/chromium", os.X_OK) else None
    )


def _screenshot(url: str, budget_ms: int, folder: Path) -> np.ndarray:
    from PIL import Image

    binary = _chromium()
    assert binary is not None
    png = folder / f"shot_{budget_ms}_{os.getpid()}.png"
    profile = folder / f"profile_{budget_ms}_{os.getpid()}"
    args = [
        binary,
        "--headless=new",
        "--no-sandbox",
        "--use-angle=swiftshader",
        "--enable-unsafe-swiftshader",
        "--disable-gpu-sandbox",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--no-first-run",
        f"--user-data-dir={profile}",
        "--window-size=800,600",
        f"--virtual-time-budget={budget_ms}",
        f"--screenshot={png}",
        url,
    ]
    try:
        subprocess.run(args, capture_output=True, timeout=120, check=False, stdin=subprocess.DEVNULL)
    finally:
        shutil.rmtree(profile, ignore_errors=True)
    assert png.exists(), f"chromium wrote no screenshot of {url}"
    with Image.open(png) as image:
        pixels = np.asarray(image.convert("RGB"), dtype=float)
    png.unlink()
    return pixels


def _assert_scene(pixels: np.ndarray) -> None:
    """Not blank: a textured picture with the floor's light grey and the segments' skin tone."""
    assert pixels.shape == (600, 800, 3)
    assert pixels.std() > 20.0
    r, g, b = pixels[..., 0], pixels[..., 1], pixels[..., 2]
    floor = (np.abs(r - b) < 20) & (np.abs(r - g) < 20) & (r > 150)
    skin = (r - b > 40) & (r > g) & (g > b)
    assert floor.mean() > 0.05, f"floor covers {floor.mean():.1%} of the picture"
    assert skin.mean() > 0.002, f"segments cover {skin.mean():.2%} of the picture"


@pytest.fixture
def loopback_site(tmp_path: Path):
    """An HTTP server on 127.0.0.1 (a free port) serving ``tmp_path``; yields its base URL."""

    class Quiet(http.server.SimpleHTTPRequestHandler):
        def log_message(self, *args: object) -> None:
            pass

    server = http.server.ThreadingHTTPServer(
        ("127.0.0.1", 0), functools.partial(Quiet, directory=str(tmp_path))
    )
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}"
    finally:
        server.shutdown()
        server.server_close()
        thread.join(10)


def test_browser_plays_the_exported_walk(
    walk4: Synthesis, body: gaitlab.Body, tmp_path: Path, loopback_site: str
) -> None:
    if _chromium() is None:
        pytest.skip(
            "headless Chromium not found (/usr/bin/chromium or chromium on PATH): apt-get install chromium"
        )
    viewer.export_html(walk4, tmp_path / "walk.html", body)
    early = _screenshot(f"{loopback_site}/walk.html", 500, tmp_path)
    late = _screenshot(f"{loopback_site}/walk.html", 2500, tmp_path)
    _assert_scene(early)
    _assert_scene(late)
    changed = (np.abs(early - late).max(axis=2) > 30).mean()
    assert changed > 0.005, f"only {changed:.2%} of the pixels changed between 0.5 s and 2.5 s"


def test_quaternions_equal_eigens_with_the_same_sign() -> None:
    import pinocchio as pin

    from gaitlab.viewer.scene import _quaternion

    rng = np.random.default_rng(3)
    rotations = [pin.utils.rpyToMatrix(*rng.uniform(-np.pi, np.pi, 3)) for _ in range(2000)]
    rotations += [pin.utils.rotate("y", a) for a in np.linspace(-np.pi, np.pi, 361)]  # all branches
    for r in rotations:
        np.testing.assert_allclose(_quaternion(r), pin.Quaternion(r).coeffs(), rtol=0, atol=1e-15)


def test_floor_steps_with_a_drifting_stance_foot(
    body: gaitlab.Body, reference: ReferenceGait, walk4: Synthesis, tmp_path: Path
) -> None:
    # scheduled heel strikes land each new pivot a few cm lower (docs/forward_dynamics.md)
    page = viewer.export_html(walk4, tmp_path / "sched.html", body)
    clips = _clips(_commands(page))
    floor = _track(clips["/meshcat/floor"], "position")[:, 2]
    sole = walk4.pivot_m[:, 1] - body.ground_pivot_height_m  # the stance foot's flat sole
    np.testing.assert_allclose(floor, sole - 0.005, atol=1e-9)  # the floor box's top at the sole
    assert floor[-1] < floor[0] - 0.05
    grid = _track(clips["/meshcat/floor_grid"], "position")[:, 2]
    np.testing.assert_allclose(grid, sole - sole[0], atol=1e-9)
    # heel strikes where the heel lands: no drift, a floor that stays put
    level = synthesize(body, reference, steps=4, rate_hz=RATE_HZ, switching="event")
    clips = _clips(_commands(viewer.export_html(level, tmp_path / "event.html", body)))
    assert "/meshcat/floor" not in clips
