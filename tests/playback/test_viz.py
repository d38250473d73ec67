"""The meshcat replay: scene building, the offline HTML in a real browser, the live server, errors.

The browser tests drive Debian's ``/usr/bin/chromium`` through Playwright (no
browser download). Without chromium or Playwright they skip, except in CI
(``CI`` set), where they fail.
"""

from __future__ import annotations

import base64
import io
import os
import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
from capture_helpers import CLOSES_AT, rgb, with_target

import dffsm
from dffsm.cli import main
from dffsm.exceptions import InvalidParameterError
from dffsm.playback import viz
from dffsm.playback.target import FREE_COLOUR, HELD_COLOUR
from dffsm.results import Result, ResultError

CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    # WebGL without a GPU: ANGLE on SwiftShader (software Vulkan)
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
]
VISUAL_KEYS = "Object.keys(viewer.scene_tree.find(['meshcat', 'robot', 'visuals']).children)"
TIME_TEXT = "document.getElementById('dffsm-time').textContent"
IN_CI = os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")

ROBOTS = {
    "paper": dict(path="paper", root="planar", guess=[0.0, -0.6, 1.2, 0.0, 0.6, -1.2]),
    "dual-ur5": dict(
        path="dual-ur5",
        root="free-flyer",
        guess=[-0.2, -1.6, 1.6, -1.6, -1.6, 0.0, 3.34, -1.6, 1.6, -1.6, -1.6, 0.0],
    ),
}


def synthetic_result(name: str = "paper", duration: float = 2.0, rate: float = 1000.0) -> Result:
    """A run made up on the robot: joints swinging, base turning, x from forward kinematics."""
    spec = ROBOTS[name]
    robot = dffsm.load_robot(spec["path"], root=spec["root"])
    n_ticks = int(round(duration * rate))
    t = np.arange(n_ticks) / rate
    q = np.tile(pin.neutral(robot.model), (n_ticks, 1))
    phase = np.arange(robot.n)
    q[:, -robot.n :] = np.asarray(spec["guess"]) + 0.5 * np.sin(1.5 * t[:, None] + phase)
    yaw = 0.2 * np.sin(t)
    if robot.root == "planar":
        q[:, 1] = 0.5
        q[:, 2], q[:, 3] = np.cos(yaw), np.sin(yaw)
    else:
        q[:, 5], q[:, 6] = np.sin(yaw / 2), np.cos(yaw / 2)  # quaternion about z
    x = np.array([robot.task_position(qk) for qk in q])
    n, nb = robot.n, robot.nb
    zeros = np.zeros((n_ticks, n))
    return Result(
        t=t,
        q=q,
        v=np.zeros((n_ticks, robot.model.nv)),
        tau=zeros,
        x=x,
        x_des=x + 0.01,
        delta=zeros,
        delta_hat=zeros,
        theta_hat=np.zeros((n_ticks, 1)),
        momentum=np.zeros((n_ticks, nb)),
        info={
            "robot": robot.source,
            "end_effectors": list(robot.end_effectors),
            "ee_dim": 2 if robot.root == "planar" else 3,
            "controller": "synthetic",
            "control_period": 1.0 / rate,
            "scenario": {
                "name": f"synthetic-{name}",
                "source": "",
                "robot": {
                    "path": spec["path"],
                    "root": spec["root"],
                    "end_effectors": list(robot.end_effectors),
                    "xacro_args": {},
                },
                "plant": {"mass_scale": 1.1, "inertia_scale": 1.1, "length_scale": 1.0},
            },
        },
    )


@pytest.fixture(scope="module")
def paper_result() -> Result:
    return synthetic_result("paper", duration=2.0)


@pytest.fixture(scope="module")
def paper_dir(tmp_path_factory: pytest.TempPathFactory, paper_result: Result) -> Path:
    folder = tmp_path_factory.mktemp("paper-result")
    paper_result.save(folder)
    return folder


@pytest.fixture(scope="module")
def other_robot_dir(tmp_path_factory: pytest.TempPathFactory, paper_result: Result) -> Path:
    """The paper run, labelled as a dual-UR5 run."""
    folder = tmp_path_factory.mktemp("other-robot")
    info = dict(paper_result.info)
    info["scenario"] = dict(info["scenario"])
    info["scenario"]["robot"] = {**info["scenario"]["robot"], "path": "dual-ur5", "root": None}
    Result(**{**paper_result.__dict__, "info": info}).save(folder)
    return folder


@pytest.fixture(scope="session")
def browser() -> Any:
    """A headless chromium, or a skip (a failure in CI) saying why there is none."""
    why = None
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        why = "Playwright is not installed (pip install playwright)"
    if why is None and not CHROMIUM.exists():
        why = f"no browser at {CHROMIUM} (apt-get install chromium)"
    if why is not None:
        if IN_CI:
            pytest.fail(f"browser tests must run in CI: {why}")
        pytest.skip(why)
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS, headless=True)
        yield b
        b.close()


class Page:
    """A browser page that records console errors and every request."""

    def __init__(self, browser: Any) -> None:
        self.page = browser.new_page(viewport={"width": 960, "height": 640})
        self.errors: list[str] = []
        self.requests: list[str] = []
        self.page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else None)
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.on("request", lambda r: self.requests.append(r.url))

    def js(self, code: str, arg: Any = None) -> Any:
        return self.page.evaluate(code, arg)

    def settle(self) -> None:
        self.js("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")
        self.page.wait_for_timeout(150)

    def pixels(self) -> np.ndarray:
        from PIL import Image

        png = self.page.screenshot()
        return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float)

    def close(self) -> None:
        self.page.close()


def visual_names(robot: dffsm.FreeFloatingRobot) -> list[str]:
    from dffsm.model.description import example_robot_data_dir

    geom = pin.buildGeomFromUrdfString(
        robot.model,
        robot.urdf,
        pin.GeometryType.VISUAL,
        package_dirs=[str(example_robot_data_dir().parent)],
    )
    return [g.name for g in geom.geometryObjects]


# ----------------------------------------------------------------------------- no browser
def test_frame_indices_decimate_to_the_display_rate() -> None:
    t = np.arange(2000) / 1000.0  # 0 .. 1.999 s at 1 kHz
    idx = viz.frame_indices(t, fps=30.0)
    # a frame every 1/30 s from 0 (60 of them up to 1.9667 s), and the last tick
    assert len(idx) == 61
    assert idx[0] == 0 and idx[-1] == 1999
    assert np.allclose(np.diff(t[idx[:-1]]), 1 / 30, atol=1e-3)
    assert len(viz.frame_indices(t, fps=30.0, speed=2.0)) == 31
    assert len(viz.frame_indices(np.arange(60001) / 1000.0, fps=30.0)) == 1801
    assert list(viz.frame_indices(np.array([0.0]), fps=60.0)) == [0]
    with pytest.raises(InvalidParameterError):
        viz.frame_indices(t, fps=0.0)
    with pytest.raises(InvalidParameterError):
        viz.frame_indices(t, fps=30.0, speed=-1.0)


def test_frame_counts_are_bounded_before_the_frames_are_made() -> None:
    """A speed near 0 is refused; a grid finer than the ticks is every tick, not 10^14 times."""
    from dffsm.playback.frames import MAX_FRAMES

    t = np.arange(2000) / 1000.0
    with pytest.raises(InvalidParameterError, match=r"speed=1e-12: .* \[0.001, 10000\]"):
        viz.frame_indices(t, fps=30.0, speed=1e-12)
    slow = viz.frame_indices(t, fps=30.0, speed=1e-3)  # a frame time of 33 us: every tick
    assert np.array_equal(slow, np.arange(2000))
    assert np.array_equal(viz.frame_indices(t, fps=30.0, speed=0.02), np.arange(2000))
    long_run = np.arange(4_000_000) / 1000.0  # 4000 s at 1 kHz: 120 000 frames at 30 fps
    with pytest.raises(InvalidParameterError) as err:
        viz.frame_indices(long_run, fps=30.0)
    assert f"120000 frames of the run's 4000 s at 30 frames/s, more than the {MAX_FRAMES}" in (
        str(err.value))
    with pytest.raises(InvalidParameterError, match="4000000 frames"):  # every tick, too many
        viz.frame_indices(long_run, fps=30.0, speed=1e-3)
    assert len(viz.frame_indices(long_run, fps=15.0)) == 60001


def test_scene_has_robot_paths_base_com_and_one_animation(paper_result: Result) -> None:
    scene = viz.build_scene(paper_result, fps=30.0)
    robot = viz.robot_for_result(paper_result)
    names = visual_names(robot)
    assert scene.visual_nodes == [f"/meshcat/robot/visuals/{n}" for n in names]
    paths = {c["path"] for c in scene.commands if c["type"] == "set_object"}
    for node in scene.visual_nodes:
        assert node in paths
    for ee in robot.end_effectors:
        assert f"/meshcat/paths/{ee}" in paths and f"/meshcat/traces/{ee}" in paths
    assert {"/meshcat/base_frame", "/meshcat/com", "/meshcat/com_start"} <= paths
    props = {(c["path"], c["property"]): c["value"] for c in scene.commands if "property" in c}
    assert props[("/Grid", "visible")] is False
    assert sum(props[("/Background", "top_color")]) < 0.6  # dark
    n_frames = len(viz.frame_indices(paper_result.t, 30.0))
    assert scene.n_frames == n_frames == 61
    anim = scene.animation["animations"]
    assert {a["path"] for a in anim} == set(scene.poses)
    assert len(scene.frame(-1)) == len(scene.poses)
    # the CoM of a run at zero momentum... here made up, so only: it is the model's
    com = scene.poses["/meshcat/com"][0]
    data = robot.model.createData()
    q0 = paper_result.q[0]
    assert np.allclose(com[0], pin.centerOfMass(robot.model, data, q0), atol=1e-9)


def test_html_is_self_contained_small_and_written_atomically(
    tmp_path: Path, paper_result: Result
) -> None:
    path = viz.to_html(paper_result, tmp_path / "sub" / "run.html")
    text = path.read_text()
    assert "MeshCat" in text and 'id="dffsm-payload"' in text
    # no resource from elsewhere: no src/href to http(s), no fetch of a URL
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", text)
    assert list(path.parent.glob(".*.tmp")) == []
    # a 60 s run (1801 frames at 30 fps) stays a few MB
    long = synthetic_result("paper", duration=60.0, rate=200.0)
    size = viz.to_html(long, tmp_path / "long.html").stat().st_size
    assert size < 4e6, size


def test_missing_meshcat_gives_an_install_hint(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "meshcat", None)
    with pytest.raises(viz.ViewerError, match="pip install"):
        viz.meshcat_module()


def test_page_template_escapes_the_title_and_fills_every_placeholder() -> None:
    from dffsm.playback import page

    title, script = '<b>"a" & $css ${x}</b>', "<script>V</script>"
    text = page.render_page(title, script, page.EMBEDDED_BOOT, "<p></p>")
    # substituted text is not expanded again: the title keeps its $ as typed
    assert "<title>&lt;b&gt;&quot;a&quot; &amp; $css ${x}&lt;/b&gt;</title>" in text
    assert "<script>V</script>" in text and "<p></p>" in text
    assert "#meshcat-pane" in text and "window.dffsm" in text and "DecompressionStream" in text
    assert text.count("$") == 4  # the title's, twice (title and heading): no placeholder left


def test_server_arguments_are_parsed_not_evaluated() -> None:
    from dffsm.playback.live import _serve_args

    assert _serve_args(["None", "4242"]) == (None, 4242)
    assert _serve_args(["7000", "4242"]) == (7000, 4242)
    for bad in (
        ["__import__('os').getpid()", "1"],
        ["7000", "os.getpid()"],
        ["7000"],
        ["70000", "1"],
        ["0", "1"],
        ["1_000", "1"],
        [" 7000", "1"],
        ["None", "0"],
    ):
        with pytest.raises(ValueError):
            _serve_args(bad)


# ----------------------------------------------------------------------------- bad input
def test_folder_without_result_is_reported(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    assert main(["view", str(tmp_path)]) == 2
    assert "no result in" in capsys.readouterr().err
    assert main(["export", str(tmp_path), "--html", str(tmp_path / "x.html")]) == 2
    err = capsys.readouterr().err
    assert "no result in" in err and "result.npz is missing" in err
    assert not (tmp_path / "x.html").exists()


def test_result_from_another_robot_is_reported(
    tmp_path: Path, other_robot_dir: Path, paper_result: Result, capsys: pytest.CaptureFixture
) -> None:
    out = tmp_path / "x.html"
    assert main(["export", str(other_robot_dir), "--html", str(out)]) == 2
    err = capsys.readouterr().err
    assert "result is from another robot" in err and "nq = 19" in err
    assert not out.exists()
    assert main(["view", str(other_robot_dir)]) == 2
    assert "result is from another robot" in capsys.readouterr().err
    ur5 = dffsm.load_robot("dual-ur5")
    with pytest.raises(viz.RobotMismatchError, match="another robot"):
        viz.build_scene(paper_result, robot=ur5)
    # same width, other geometry: caught by the forward kinematics
    variant = dffsm.load_robot("paper", xacro_args={"a_lengths": "0.3 0.9 0.9"})
    with pytest.raises(viz.RobotMismatchError, match="forward kinematics"):
        viz.build_scene(paper_result, robot=variant)
    no_robot = Result(**{**paper_result.__dict__, "info": {}})
    with pytest.raises(ResultError, match="which robot"):
        viz.build_scene(no_robot)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_port_in_use_is_reported_with_its_number(
    paper_dir: Path, capsys: pytest.CaptureFixture
) -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        assert main(["view", str(paper_dir), "--port", str(port)]) == 2
        err = capsys.readouterr().err
        assert f"port {port}" in err and "in use" in err
        with pytest.raises(viz.PortInUseError) as info:
            viz.LiveViewer(port)
        assert info.value.port == port


# ----------------------------------------------------------------------------- browser
def open_export(browser: Any, path: Path) -> Page:
    page = Page(browser)
    page.page.goto(path.resolve().as_uri())
    page.page.wait_for_function("window.dffsm && window.dffsm.ready === true", timeout=30000)
    page.settle()
    return page


@pytest.mark.slow
@pytest.mark.parametrize("name", ["paper", "dual-ur5"])
def test_exported_html_plays_in_a_browser(browser: Any, tmp_path: Path, name: str) -> None:
    duration, fps = (2.0, 30.0) if name == "paper" else (1.0, 20.0)
    result = synthetic_result(name, duration=duration)
    loop = name == "dual-ur5"
    path = viz.to_html(result, tmp_path / f"{name}.html", fps=fps, loop=loop)
    robot = viz.robot_for_result(result)
    page = open_export(browser, path)
    try:
        # the robot's links, each a mesh, in the three.js scene
        names = visual_names(robot)
        found = page.js(
            """names => names.map(n => {
                const g = viewer.scene.getObjectByName(n);
                if (!g) return null;
                let meshes = 0;
                g.traverse(o => { if (o.isMesh) meshes += 1; });
                return meshes;
            })""",
            names,
        )
        assert all(m for m in found), dict(zip(names, found, strict=True))
        keys = page.js(VISUAL_KEYS)
        assert keys == names
        # one animation: every moving node, with the decimated number of frames
        n_frames = len(viz.frame_indices(result.t, fps))
        assert n_frames == int(duration * fps) + 1 or n_frames == int(duration * fps) + 2
        tracks = page.js("viewer.animator.actions.map(a => a._clip.tracks[0].times.length)")
        assert len(tracks) == len(names) + 2 + 1 + 1  # visuals, targets, base, CoM
        # each track keeps the key frames its interpolation needs, the first and last ones
        assert all(2 <= n <= n_frames for n in tracks), (tracks, n_frames)
        ends = page.js("viewer.animator.actions.map(a => a._clip.tracks.map("
                       "t => [t.times[0], t.times[t.times.length - 1]]))")  # fmt: skip
        clip_end = (n_frames - 1) / fps
        for node in ends:
            for start, end in node:
                assert start == 0.0 and end == pytest.approx(clip_end, rel=1e-5, abs=0.05)
        repetitions = page.js("viewer.animator.actions.map(a => a.repetitions === Infinity)")
        assert set(repetitions) == {loop}
        # first frame and a later one: not blank, and different
        page.js("dffsm.seek(0)")
        page.settle()
        first = page.pixels()
        assert page.js(TIME_TEXT).startswith("t = 0.00 s")
        later_t = 0.8 * duration
        page.js(f"dffsm.seek({later_t})")
        page.settle()
        later = page.pixels()
        assert page.js("viewer.animator.time") == pytest.approx(later_t)
        assert f"t = {later_t:.2f} s" in page.js(TIME_TEXT)
        assert first.std() > 8.0 and later.std() > 8.0
        assert np.abs(first - later).mean() > 0.05
        assert np.count_nonzero(np.abs(first - later).max(axis=2) > 30) > 200
        # the trace grew with the time
        counts = page.js(
            "(() => { const c = []; viewer.scene.traverse(o => { if (o.userData.dffsm_trace)"
            " c.push(o.geometry.drawRange.count); }); return c; })()"
        )
        assert counts and all(1 < c <= n_frames for c in counts)
        # offline: the file itself, nothing else
        assert page.requests
        assert all(u.startswith(("file:", "data:", "blob:")) for u in page.requests), page.requests
        assert page.errors == []
    finally:
        page.close()


@pytest.mark.slow
def test_exported_page_screenshot_looks_right(
    browser: Any, tmp_path: Path, paper_result: Result
) -> None:
    """Dark background around the edges, the robot in the middle."""
    page = open_export(browser, viz.to_html(paper_result, tmp_path / "p.html"))
    try:
        page.js("dffsm.seek(1.0)")
        page.settle()
        img = page.pixels()
        border = np.concatenate([img[-40:].reshape(-1, 3), img[:, -40:].reshape(-1, 3)])
        assert border.mean() < 60  # dark
        centre = img[160:480, 240:720]
        assert centre.std() > 15  # something drawn there
    finally:
        page.close()


@pytest.mark.slow
def test_exported_capture_target_moves_and_turns_green(
    browser: Any, tmp_path: Path, paper_result: Result
) -> None:
    """The target's box at its logged position, grey before the closure and green after."""
    result = with_target(paper_result)
    page = open_export(browser, viz.to_html(result, tmp_path / "c.html"))
    node = "viewer.scene_tree.find(['meshcat', 'capture_target'])"
    try:
        for t in (0.5, CLOSES_AT - 0.1, CLOSES_AT + 0.1, 1.9):
            page.js(f"dffsm.seek({t})")
            page.settle()
            colour = page.js(f"{node}.children['<object>'].object.material.color.toArray()")
            held = HELD_COLOUR if t >= CLOSES_AT else FREE_COLOUR
            assert np.allclose(colour, rgb(held), atol=1e-6)
            position = page.js(f"{node}.object.position.toArray()")
            k = int(np.argmin(np.abs(result.t - t)))
            assert np.allclose(position, result.target_q[k, :3], atol=2e-3)
        assert page.errors == []
    finally:
        page.close()


# ----------------------------------------------------------------------------- live viewer
def server_commands(html_text: str) -> list[dict[str, Any]]:
    """The commands in meshcat's get_scene page."""
    import umsgpack

    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html_text)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def gone(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    return False


@pytest.mark.slow
def test_live_viewer_accepts_scene_and_frames_and_leaves_nothing(
    paper_result: Result, request: pytest.FixtureRequest
) -> None:
    scene = viz.build_scene(paper_result, fps=10.0)
    with viz.LiveViewer() as live:
        pid = live.process.pid
        assert live.url.startswith("http://127.0.0.1:")
        assert live.zmq_url.startswith("tcp://127.0.0.1:")
        live.load(scene)
        for j in range(3):
            live.send(scene.frame(j))
        held = server_commands(live.scene_html())
        paths = {c.get("path") for c in held if c["type"] == "set_object"}
        assert set(scene.visual_nodes) <= paths
        assert any(c["type"] == "set_animation" for c in held)
        if CHROMIUM.exists():  # the page the server hands out shows the robot
            b = request.getfixturevalue("browser")
            page = Page(b)
            try:
                page.page.goto(live.url)
                page.page.wait_for_function("viewer.animator.actions.length > 0", timeout=20000)
                keys = page.js(VISUAL_KEYS)
                assert keys == [n.rsplit("/", 1)[1] for n in scene.visual_nodes]
                assert page.errors == []
            finally:
                page.close()
    assert not live.running
    assert live.process.returncode is not None
    assert gone(pid)


def children_of(pid: int) -> list[int]:
    out = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        out += [int(c) for c in (task / "children").read_text().split()]
    return out


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs /proc")
def test_view_command_stops_on_ctrl_c_without_leftovers(paper_dir: Path) -> None:
    port = free_port()
    proc = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys; from dffsm.cli import main; sys.exit(main())",
            "view",
            str(paper_dir),
            "--port",
            str(port),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()
        assert f"http://127.0.0.1:{port}/static/" in line, line + proc.stderr.read()
        servers = children_of(proc.pid)
        assert len(servers) == 1
        with socket.create_connection(("127.0.0.1", port), timeout=5):
            pass
        time.sleep(0.3)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    assert "stopped" in out
    assert all(gone(pid) for pid in servers)
    with socket.socket() as s:  # the port is free again
        s.bind(("127.0.0.1", port))


def test_run_writes_html(tmp_path: Path) -> None:
    scenario = Path(__file__).resolve().parents[2] / "sims" / "paper.toml"
    out = tmp_path / "run"
    html_file = tmp_path / "run.html"
    code = main(
        [
            "run",
            str(scenario),
            "--out",
            str(out),
            "--duration",
            "0.5",
            "--no-plots",
            "--quiet",
            "--html",
            str(html_file),
        ]
    )
    assert code == 0
    assert (out / "result.npz").is_file() and html_file.stat().st_size > 500_000
    assert main(["export", str(out), "--html", str(tmp_path / "again.html"), "--fps", "50"]) == 0


@pytest.mark.slow
def test_a_minute_of_a_14_joint_robot_is_a_page_under_2_mb(tmp_path):
    """Baxter's COLLADA meshes are 20 MB as files: the page simplifies them, keeps key frames."""
    scenario = dffsm.load_scenario(Path(__file__).resolve().parents[2] / "sims" / "baxter.toml")
    result = dffsm.simulate(scenario, duration=60.0)
    assert result.tau.shape[1] == 14
    page = viz.to_html(result, tmp_path / "baxter.html", fps=30.0)
    size = page.stat().st_size
    assert size < 2_000_000, f"{size / 1e6:.2f} MB"
    scene = viz.build_scene(result, fps=30.0, mesh_faces=1500)
    meshes = [c for c in scene.commands if c.get("type") == "set_object"
              and c["object"].get("object", {}).get("type") == "_meshfile_object"]  # fmt: skip
    assert meshes == []  # every COLLADA file became triangles
