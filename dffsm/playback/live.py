"""The live viewer: meshcat's server on loopback in a child process, fed with a scene.

:class:`LiveViewer` starts the server (:func:`_serve`, run in a fresh
interpreter), reads its URLs and sends it commands over ZeroMQ; :func:`show`
(``dffsm view DIR``) builds a result's scene, serves it and waits for Ctrl-C.
The server hands out the dffsm page (``assets/page.html`` with the live boot
script) and exits by itself when its parent is gone.
"""

from __future__ import annotations

import atexit
import os
import re
import select
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import IO, TYPE_CHECKING, Any

from ..exceptions import InvalidParameterError
from ..results import Result
from .backend import meshcat_module, packb
from .errors import PortInUseError, ViewerError
from .frames import LIVE_FPS
from .notebook import iframe, in_notebook
from .page import LIVE_BOOT, render_page
from .scene import Scene, build_scene

if TYPE_CHECKING:
    from ..model.robot import FreeFloatingRobot

__all__ = ["LiveViewer", "show"]

# The child's command line carries data only (the port and the parent's pid):
# _serve_args parses it, nothing from it is ever evaluated as code.
_SERVE_CODE = "import sys; from dffsm.playback.live import _serve_main; _serve_main(sys.argv[1:])"
_DECIMAL = re.compile(r"[0-9]{1,10}")


def _check_port_free(port: int) -> None:
    if not 0 < port < 65536:
        raise InvalidParameterError("port", port, "a TCP port is in 1..65535")
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(("127.0.0.1", port))
        except OSError as exc:
            raise PortInUseError(port) from exc


def _serve_argv(port: int | None, parent: int) -> list[str]:
    """The server's arguments, as :func:`_serve_args` reads them."""
    return ["None" if port is None else str(int(port)), str(int(parent))]


def _serve_args(argv: Sequence[str]) -> tuple[int | None, int]:
    """Parse the server's command line: a port (or ``None``) and the parent's process id.

    Args:
        argv: The two arguments (decimal digits, or ``None`` for the port).

    Returns:
        The port (None: the first free one) and the parent's process id.

    Raises:
        ValueError: If the arguments are not that.
    """
    if len(argv) != 2:
        raise ValueError(f"expected a port and a parent process id, got {list(argv)!r}")
    port_text, parent_text = argv
    port: int | None = None
    if port_text != "None":
        if not _DECIMAL.fullmatch(port_text) or not 0 < int(port_text) < 65536:
            raise ValueError(f"the port must be None or in 1..65535, got {port_text!r}")
        port = int(port_text)
    if not _DECIMAL.fullmatch(parent_text) or int(parent_text) == 0:
        raise ValueError(f"the parent must be a process id, got {parent_text!r}")
    return port, int(parent_text)


def _serve_main(argv: Sequence[str]) -> None:
    """Child-process entry point: parse the arguments, then :func:`_serve`."""
    _serve(*_serve_args(argv))


def _serve(port: int | None, parent: int) -> None:
    """Run meshcat's server on loopback with the dffsm page (child-process entry point).

    Prints ``zmq_url=...`` and ``web_url=...`` on stdout, then serves until
    terminated or until the parent process is gone.

    Args:
        port: Web port (None: the first free one from 7000).
        parent: The parent's process id.
    """
    import tornado.ioloop
    import tornado.web
    from meshcat.servers import zmqserver as zs

    page = render_page("dffsm viewer", '<script src="main.min.js"></script>', LIVE_BOOT)

    class PageHandler(tornado.web.RequestHandler):
        def get(self) -> None:
            self.set_header("Content-Type", "text/html; charset=utf-8")
            self.set_header("Cache-Control", "no-store")
            self.write(page)

    class NoIcon(tornado.web.RequestHandler):
        def get(self) -> None:
            self.set_status(204)

    class LoopbackApplication(tornado.web.Application):
        def listen(self, port: int, address: str | None = None, **kwargs: Any) -> Any:
            return super().listen(port, "127.0.0.1", **kwargs)

    class Bridge(zs.ZMQWebSocketBridge):
        def make_app(self) -> tornado.web.Application:
            return LoopbackApplication(
                [
                    (r"/static/(?:index\.html)?", PageHandler),
                    (r"/(?:static/)?favicon\.ico", NoIcon),
                    (
                        r"/static/(.*)",
                        zs.StaticFileHandlerNoCache,
                        {"path": zs.VIEWER_ROOT, "default_filename": zs.VIEWER_HTML},
                    ),
                    (r"/", zs.WebSocketHandler, {"bridge": self}),
                ]
            )

    bridge = Bridge(host="127.0.0.1", port=port)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    sys.stdout = sys.stderr

    def watch_parent() -> None:
        if os.getppid() != parent:
            bridge.ioloop.stop()

    tornado.ioloop.PeriodicCallback(watch_parent, 500).start()
    bridge.run()


class LiveViewer:
    """A meshcat server on loopback (a child process) and a client that feeds it.

    Use it as a context manager, or call :meth:`close`: the server process is
    terminated and reaped, none is left behind.

    Attributes:
        url: The page to open in a browser.
        zmq_url: The server's command socket.
        process: The server process.
    """

    def __init__(self, port: int | None = None, *, timeout: float = 30.0) -> None:
        """Start the server and connect to it.

        Args:
            port: Web port on 127.0.0.1 (None: the first free one from 7000).
            timeout: Seconds to wait for the server to start and to answer.

        Raises:
            ViewerError: If meshcat is missing or the server does not start.
            PortInUseError: If ``port`` is taken.
        """
        meshcat_module()
        import zmq

        if port is not None:
            _check_port_free(port)
        self._timeout = timeout
        self._closed = False
        self._socket: Any = None
        self._stderr: IO[bytes] = tempfile.TemporaryFile()
        self.process = subprocess.Popen(
            [sys.executable, "-u", "-c", _SERVE_CODE, *_serve_argv(port, os.getpid())],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=self._stderr,
            start_new_session=True,
        )
        atexit.register(self.close)
        try:
            urls = self._read_urls(port)
        except BaseException:
            self.close()
            raise
        self.zmq_url, self.url = urls["zmq_url"], urls["web_url"]
        self._socket = zmq.Context.instance().socket(zmq.REQ)
        self._socket.setsockopt(zmq.LINGER, 0)
        self._socket.setsockopt(zmq.RCVTIMEO, int(timeout * 1000))
        self._socket.setsockopt(zmq.SNDTIMEO, int(timeout * 1000))
        self._socket.connect(self.zmq_url)

    def _server_error(self) -> str:
        self._stderr.seek(0)
        lines = self._stderr.read().decode("utf-8", "replace").strip().splitlines()
        return lines[-1] if lines else "(no message)"

    def _read_urls(self, port: int | None) -> dict[str, str]:
        assert self.process.stdout is not None
        fd = self.process.stdout.fileno()
        deadline = time.monotonic() + self._timeout
        buf = b""
        urls: dict[str, str] = {}
        while "web_url" not in urls:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise ViewerError(f"the meshcat server did not start within {self._timeout:g} s")
            ready, _, _ = select.select([fd], [], [], min(remaining, 0.2))
            chunk = os.read(fd, 4096) if ready else b""
            if ready and not chunk:
                self.process.wait(timeout=self._timeout)
                why = self._server_error()
                if port is not None and "in use" in why.lower():
                    raise PortInUseError(port)
                raise ViewerError(f"the meshcat server exited at start: {why}")
            buf += chunk
            *done, buf = buf.split(b"\n")
            for line in done:
                key, sep, value = line.decode().strip().partition("=")
                if sep and key in ("zmq_url", "web_url"):
                    urls[key] = value
        return urls

    @property
    def running(self) -> bool:
        """Whether the server process is alive."""
        return not self._closed and self.process.poll() is None

    def _request(self, frames: list[bytes]) -> bytes:
        import zmq

        if not self.running:
            raise ViewerError(f"the meshcat server is not running: {self._server_error()}")
        try:
            self._socket.send_multipart(frames)
            return bytes(self._socket.recv())
        except zmq.ZMQError as exc:
            self.close()
            raise ViewerError(f"the meshcat server stopped answering: {exc}") from exc

    def send(self, commands: Iterable[Mapping[str, Any]]) -> None:
        """Send lowered meshcat commands (as :class:`Scene` holds them).

        Raises:
            ViewerError: If the server does not accept them.
        """
        for cmd in commands:
            reply = self._request(
                [str(cmd["type"]).encode(), str(cmd.get("path", "")).encode(), packb(dict(cmd))]
            )
            if reply != b"ok":
                raise ViewerError(f"the meshcat server refused {cmd['type']}: {reply!r}")

    def load(self, scene: Scene) -> None:
        """Replace what the server shows by a scene and its animation."""
        self.send([{"type": "delete", "path": "/meshcat"}])
        self.send(scene.all_commands())

    def scene_html(self) -> str:
        """What the server holds, as meshcat's static HTML (its ``get_scene``).

        Returns:
            The page text.
        """
        return self._request([b"get_scene"]).decode("utf-8")

    def close(self) -> None:
        """Stop the server and wait for it to exit (idempotent)."""
        if self._closed:
            return
        self._closed = True
        atexit.unregister(self.close)
        if self._socket is not None:
            self._socket.close(linger=0)
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        if self.process.stdout is not None:
            self.process.stdout.close()
        self._stderr.close()

    def _repr_html_(self) -> str:
        """The viewer's page in an ``<iframe>`` (Jupyter's rich display)."""
        return iframe(src=self.url)

    def __enter__(self) -> LiveViewer:
        """The viewer, already serving: the server started in ``__init__``."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Stop the server (:meth:`close`), on an error too, which then propagates."""
        self.close()


def show(
    result: Result,
    *,
    speed: float = 1.0,
    loop: bool = False,
    fps: float = LIVE_FPS,
    port: int | None = None,
    block: bool | None = None,
    robot: FreeFloatingRobot | None = None,
    log: Callable[[str], None] | None = None,
) -> LiveViewer:
    """Play a result in meshcat, served on loopback.

    Args:
        result: The run.
        speed: Playback speed factor (1 = real time).
        loop: Repeat forever.
        fps: Display rate [frames/s].
        port: Web port on 127.0.0.1 (None: the first free one from 7000).
        block: Serve until Ctrl-C (then stop the server); else return at once
            with the viewer running (close it when done; in a notebook it
            displays as the viewer's page). Default: block, except in a
            Jupyter kernel, where a blocking call would hang the cell.
        robot: The robot (default: rebuilt from the result's scenario).
        log: Where the URL and hints go (default: standard output, flushed).

    Returns:
        The viewer (closed when ``block``).

    Raises:
        ViewerError: If meshcat is missing or the server fails.
        PortInUseError: If ``port`` is taken.
        RobotMismatchError: If the result is from another robot.
    """
    if log is None:
        log = _say
    if block is None:
        block = not in_notebook()
    scene = build_scene(result, fps=fps, speed=speed, loop=loop, robot=robot)
    viewer = LiveViewer(port)
    try:
        viewer.load(scene)
    except BaseException:
        viewer.close()
        raise
    log(f"meshcat viewer: {viewer.url}")
    log(
        f"  {scene.title}: {scene.n_frames} frames at {scene.fps:g} fps, speed x{scene.speed:g}"
        + (", looping" if loop else "")
    )
    if not block:
        return viewer
    log("  open the URL in a browser (controls: top right); Ctrl-C stops the server")
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _interrupt)  # `kill` stops it cleanly too
    try:
        while viewer.running:
            time.sleep(0.2)
        raise ViewerError(f"the meshcat server exited: {viewer._server_error()}")
    except KeyboardInterrupt:
        log("stopped")
    finally:
        viewer.close()
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    return viewer


def _say(message: str) -> None:
    print(message, flush=True)


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt
