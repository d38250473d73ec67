"""Figures drawn in child processes, while the parent runs the loop and writes the result.

``dffsm run`` starts :class:`FigureWorkers` before it builds the model. A
child imports matplotlib and the registered figures' modules and draws a
throw-away figure to load the fonts (half a second), then forks a second
child from itself, which inherits both and builds the scenario's robot (what
``jhat_error`` draws from: most of its cost); all while the parent builds the
model and runs the loop on the other core. Once the loop ends the parent
copies the result's arrays into memory it shares with the children (an
anonymous mapping made before the fork: no file, and nothing left behind by a
kill), hands the figures out one at a time, by their registered cost
(:data:`dffsm.registry.FIGURES`): the costliest to the child that built the
robot, then the costliest left to whichever child is free; and writes
``result.npz`` while they draw (a result too big for the mapping is written
first, and read back from the file). Each job carries the figure's registry
entry, so a figure registered after the children started is drawn too. The
children are forked before the parent imports numba or Pinocchio (no threads
to copy), and exit when the parent closes their pipe or is gone.
"""

from __future__ import annotations

import contextlib
import mmap
import multiprocessing
import os
import signal
import sys
import time
import traceback
from collections.abc import Callable, Mapping, Sequence
from multiprocessing.connection import wait as wait_for
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from ..exceptions import DffsmError
from ..registry import FIGURES, FigureEntry
from ..results import Result
from .options import FigureOptions

__all__ = ["SHARED_BYTES", "FigureWorkers", "by_cost", "next_figure"]

#: Size of the memory the result's arrays are handed over in [bytes]. It is
#: address space, not memory, until written; the children read a larger result from
#: its ``result.npz``.
SHARED_BYTES = 1 << 29
_ALIGN = 64
T = TypeVar("T")


def _start(conns: Sequence[Any], inherited: Sequence[Any], shared: Any) -> None:
    """The first child: import pyplot, warm up, fork the other children from itself, serve.

    The copies inherit the imports and the warm font caches, so the half second
    of both is spent once, while the parent is busy. Where processes are
    spawned, each child is started with one pipe and forks nothing. A child
    that cannot start closes its pipes: the parent then draws what is left.

    ``inherited`` are the parent's ends of the pipes, copied by the fork: closed
    here, or a child would hold its own pipe open and never see the parent close it.
    """
    run = os.getppid()  # the dffsm process the figures are for
    _die_with_parent(signal.SIGKILL)
    for end in inherited:
        end.close()
    try:
        from matplotlib.backends import backend_agg  # noqa: F401 - imported ahead, for saving

        from . import motion, plots  # noqa: F401 - imported ahead, for prepare and drawing
    except (Exception, KeyboardInterrupt):  # the parent meets it again, and says it
        return
    for entry in list(FIGURES.values()):  # imported ahead, for drawing
        try:
            entry.load()
        except KeyboardInterrupt:
            return
        except Exception:  # any: drawing that figure meets it again and reports it
            pass
    try:
        _warm_up()
    except KeyboardInterrupt:
        return
    except Exception:  # any: it only gives the first figure a head start
        pass
    copies: list[int] = []
    # if the parent gives up waiting for this child, the copies go with it
    signal.signal(signal.SIGTERM, lambda *_: _stop(copies))
    for conn in conns[1:]:
        try:
            pid = os.fork()
        except OSError:  # closing its pipe tells the parent
            conn.close()
            continue
        if pid == 0:
            _copy(conn, conns, shared, run)
        copies.append(pid)
        conn.close()
    try:
        _serve(conns[0], shared)
    finally:
        for pid in copies:
            os.waitpid(pid, 0)


def _die_with_parent(sig: int) -> None:
    """Ask Linux to send this figure process ``sig`` when its parent dies.

    A run killed with SIGKILL cannot stop its children; without this they would
    go on drawing, and writing figures into its folder, after it. Elsewhere the
    closed pipe stops them after the figure under way.
    """
    parent = os.getppid()
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, sig, 0, 0, 0)
    except (OSError, AttributeError):  # not Linux: no prctl
        return
    if os.getppid() != parent:  # the parent died before the request took effect
        os.kill(os.getpid(), sig)


def _gone(pid: int) -> bool:
    """Whether process ``pid`` has ended (a zombie has: it waits only to be reaped)."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as fh:
            return fh.read().rpartition(")")[2].split()[0] == "Z"
    except OSError:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return True
        except OSError:
            return False
        return False


#: prctl's option that names the signal a process gets when its parent dies (linux/prctl.h).
_PR_SET_PDEATHSIG = 1


def _copy(conn: Any, conns: Sequence[Any], shared: Any, run: int) -> None:
    """A forked copy: serve its own pipe only, then leave without the parent's clean-up.

    Its parent is the first child, which may die of one figure while the run
    goes on: the copy then keeps drawing. It leaves at once when the run itself
    is gone.
    """
    code = 0
    signal.signal(signal.SIGUSR1, lambda *_: os._exit(1) if _gone(run) else None)
    _die_with_parent(signal.SIGUSR1)
    try:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        for other in conns:
            if other is not conn:
                other.close()
        _serve(conn, shared)
    except BaseException:  # a bug here: say it, since nothing else will
        traceback.print_exc()
        code = 1
    finally:
        os._exit(code)


def _stop(copies: Sequence[int]) -> None:
    """End the copies, then this process (its SIGTERM handler)."""
    for pid in copies:
        try:
            os.kill(pid, signal.SIGTERM)
        except OSError:  # gone already
            pass
    os._exit(1)


def _serve(conn: Any, shared: Any) -> None:
    """Serve ``prepare``, a result (``shared`` or ``file``) and ``draw`` jobs until EOF.

    A pipe the parent has closed ends it quietly: the parent stopped waiting.
    """
    from . import motion
    from .plots import draw

    result: Result | None = None
    unreadable = "none was sent"
    try:
        while True:
            try:
                job = conn.recv()
            except (EOFError, OSError):
                return
            if job[0] == "prepare":
                try:
                    motion.prepare(job[1])
                except Exception:  # any: drawing jhat_error meets it again and reports it
                    pass
                continue
            if job[0] in ("shared", "file"):
                try:
                    result = _received(job, shared)
                except Exception as exc:  # any: each figure then reports it
                    result, unreadable = None, f"{type(exc).__name__}: {exc}"
                continue
            _, entry, folder, fmt, options = job
            start = time.perf_counter()
            try:
                if result is None:
                    raise DffsmError(f"no result to draw: {unreadable}")
                written = draw(entry, result, folder, fmt, options)
            except Exception as exc:  # any: the parent reports it (a dead child says nothing)
                reply = ("error", f"{entry.name}: {type(exc).__name__}: {exc}", 0.0)
            else:
                reply = ("ok", str(written), time.perf_counter() - start)
            try:
                conn.send(reply)
            except OSError:
                return
    except KeyboardInterrupt:
        return


def _warm_up() -> None:
    """Draw a small throw-away figure, while the parent is still busy.

    A process's first figure loads the fonts, renders their glyphs and sets up
    the log-axis tick labels: 0.1-0.2 s that would otherwise fall on the first
    real figure, after the loop.
    """
    import io

    from .figkit import new_figure, panel_title

    fig = new_figure(figsize=(4, 3))
    lin, log = fig.subplots(1, 2)
    lin.plot([0.0, 1.0], [0.0, -1.5], "--", label="a")
    lin.legend(fontsize="small")
    lin.tick_params(labelsize="x-small")
    panel_title(lin, "warm-up", fontsize="small")
    log.semilogy([0.0, 1.0, 2.0], [1e-4, 1e-2, 1.0], label="b")
    log.legend(fontsize="x-small")
    log.set_xlabel("t [s]")
    panel_title(log, "warm-up")
    fig.suptitle("warm-up")
    fig.savefig(io.BytesIO(), format="png", dpi=60)


def _handoff(result: Result, folder: Path, shared: Any) -> tuple[Any, ...] | None:
    """The arrays' places in ``shared`` once copied there, for a child to rebuild ``result``.

    None when nothing is shared (processes spawned, or no mapping to be had)
    or the arrays do not fit: the children then read ``result.npz``.
    """
    arrays = {name: np.ascontiguousarray(a) for name, a in result.arrays().items()}
    if shared is None or sum(a.nbytes + _ALIGN for a in arrays.values()) > len(shared):
        return None
    layout, offset = [], 0
    for name, a in arrays.items():
        np.frombuffer(shared, dtype=a.dtype, count=a.size, offset=offset)[:] = a.reshape(-1)
        layout.append((name, offset, a.shape, a.dtype.str))
        offset += -(-a.nbytes // _ALIGN) * _ALIGN
    return ("shared", layout, result.info, str(folder.resolve()))


def _received(handoff: tuple[Any, ...], shared: Any) -> Result:
    """The result a handoff describes: views of the shared memory, or ``result.npz`` read."""
    from ..results import load_result

    if handoff[0] == "file":
        return load_result(handoff[1])
    _, layout, info, folder = handoff
    arrays = {}
    for name, offset, shape, dtype in layout:
        view = np.frombuffer(
            shared, dtype=np.dtype(dtype), count=int(np.prod(shape)), offset=offset
        )
        view.flags.writeable = False  # the parent's arrays: a figure only reads them
        arrays[name] = view.reshape(shape)
    return Result(**arrays, info=info, folder=folder)


def by_cost(figures: Sequence[FigureEntry]) -> list[str]:
    """The figures' names in the order they are handed out: the costliest first.

    Args:
        figures: Their entries (:func:`~dffsm.playback.plots.figures`), whose
            ``cost`` is about how long each takes to draw [s].

    Returns:
        The names, reordered (ties keep their order).
    """
    return [entry.name for entry in sorted(figures, key=lambda entry: -entry.cost)]


def next_figure(
    queue: Sequence[str], kept: str | None, prepared: bool, prepared_alive: bool
) -> str | None:
    """The figure a free child draws next, from the ones not yet handed out.

    The costliest figure of the result (``kept``: the first of :func:`by_cost`)
    waits for the child that prepared during the loop (built the scenario's
    robot: ``jhat_error``'s cost is mostly that), which takes it first; another
    child takes it only if that one is gone. The rest go costliest first.

    Args:
        queue: The figures not handed out yet, in :func:`by_cost` order.
        kept: The figure kept for the prepared child (None: none is).
        prepared: Whether the free child is the prepared one.
        prepared_alive: Whether the prepared child is still there.

    Returns:
        The figure, or None when none is left for this child.
    """
    if prepared and kept is not None and kept in queue:
        return kept
    for stem in queue:
        if stem != kept or prepared or not prepared_alive:
            return stem
    return None


class FigureWorkers:
    """Child processes that draw a result's figures (:func:`~dffsm.playback.plots.save_all`).

    Use it as a context manager (or call :meth:`close`): the children are
    stopped and reaped. A child still drawing after five seconds is terminated,
    and the copies it forked with it.

    Attributes:
        draw_s: The longest time a child spent drawing the last result's figures [s].
    """

    def __init__(self, workers: int = 2) -> None:
        """Start the children (forked on Linux, spawned elsewhere).

        Args:
            workers: How many (the figures are handed out between them).
        """
        method = "fork" if sys.platform.startswith("linux") else "spawn"
        ctx: Any = multiprocessing.get_context(method)
        self._shared = _shared_memory() if method == "fork" else None
        pipes = [ctx.Pipe() for _ in range(max(1, workers))]
        self._conns: list[Any] = [ours for ours, _ in pipes]
        theirs = [child for _, child in pipes]
        # forked: one child, which forks the others; spawned: one each
        groups = [theirs] if method == "fork" else [[child] for child in theirs]
        self._processes: list[Any] = []
        for group in groups:
            inherited = self._conns if method == "fork" else []
            process = ctx.Process(target=_start, args=(group, inherited, self._shared), daemon=True)
            process.start()
            self._processes.append(process)
        for child in theirs:
            child.close()
        self._alive = set(range(len(self._conns)))
        self._figures: dict[str, FigureEntry] = {}
        self._queue: list[str] = []
        self._kept: str | None = None
        self._busy: dict[int, str] = {}
        self._order: list[str] = []
        self._job: tuple[Path, str, FigureOptions] = (Path(), "png", FigureOptions())
        self._result: Result | None = None
        self._spent = [0.0] * len(self._conns)
        self._submitted = 0.0
        self.draw_s = 0.0

    @property
    def _prepared(self) -> int:
        return len(self._conns) - 1

    def prepare(self, scenario: Mapping[str, Any]) -> None:
        """Let the last child build the scenario's robot now (for ``jhat_error``).

        That child then draws the costliest figure first (:func:`next_figure`).

        Args:
            scenario: The resolved scenario (``Scenario.to_dict()``).
        """
        self._send(self._prepared, ("prepare", dict(scenario)))

    def submit(
        self,
        result: Result,
        folder: str | Path,
        fmt: str,
        options: FigureOptions,
        save: Callable[[], T],
    ) -> T:
        """Hand the children a result to draw into ``folder``, and save it meanwhile.

        The arrays go through the shared memory when they fit, and ``save``
        runs while the children draw; otherwise ``save`` runs first and the
        children read ``folder/result.npz``. :meth:`wait` collects the figures.

        Args:
            result: The run.
            folder: Where the figures go (created if missing).
            fmt: ``"png"``, ``"pdf"`` or ``"svg"``.
            options: How to draw (style, size, resolution, plane).
            save: Writes ``result.npz`` into ``folder`` (:meth:`~dffsm.results.Result.save`).

        Returns:
            What ``save`` returned.

        Raises:
            DffsmError: If the figures of an earlier :meth:`submit` are not
                collected yet.
            Exception: What ``save`` raises (an ``OutputError``), as it is; the
                children may finish the figure they are drawing until :meth:`close`.
        """
        from .plots import figures

        if self._busy or self._queue:
            raise DffsmError("figures are still being drawn: wait() for them first")
        folder = Path(folder)
        chosen = figures(result)
        self._figures = {entry.name: entry for entry in chosen}
        self._order = list(self._figures)
        self._queue = by_cost(chosen)
        self._kept = self._queue[0] if self._queue else None
        self._job = (folder, fmt, options)
        self._result = result
        self._spent = [0.0] * len(self._conns)
        self._submitted = time.time()
        handoff = _handoff(result, folder, self._shared)
        if handoff is None:  # the children read the file: it must be there first
            saved = save()
            self._hand_over(("file", str(folder)))
            return saved
        self._hand_over(handoff)
        return save()

    def _hand_over(self, handoff: tuple[Any, ...]) -> None:
        """Send every child the result, then each its first figure."""
        for k in sorted(self._alive):
            self._send(k, handoff)
        self._hand_out_all()

    def wait(self) -> list[Path]:
        """The files the children wrote for the last :meth:`submit`.

        A figure that fails, or kills its child, does not stop the others;
        figures no child is left to draw are drawn here.

        Returns:
            The figures, in :func:`~dffsm.playback.plots.figure_names` order.

        Raises:
            DffsmError: If a figure failed, or a child died drawing one.
        """
        written: list[Path] = []
        problems: list[str] = []
        while self._busy:
            ready = wait_for([self._conns[k] for k in self._busy])
            for k in [k for k in list(self._busy) if self._conns[k] in ready]:
                stem = self._busy.pop(k)
                try:
                    status, payload, draw_s = self._conns[k].recv()
                except (EOFError, OSError):  # a reset, when it died with a job unread
                    problems.append(f"{stem}: its figure process died{self._exit_status(k)}")
                    self._alive.discard(k)
                    self._remove_temporary(stem)
                    continue
                if status == "ok":
                    written.append(Path(payload))
                    self._spent[k] += draw_s
                else:
                    problems.append(payload)
            self._hand_out_all()
        written += self._draw_here(problems)
        self.draw_s = max(self._spent, default=0.0)
        if problems:
            raise DffsmError(f"no figures: {'; '.join(problems)}")
        rank = {stem: i for i, stem in enumerate(self._order)}
        return sorted(written, key=lambda p: rank.get(p.stem, len(rank)))

    def _hand_out_all(self) -> None:
        """Give every idle child its next figure (again, should one turn out gone)."""
        while True:
            alive = len(self._alive)
            for k in sorted(self._alive - set(self._busy), reverse=True):  # prepared first
                self._hand_out(k)
            if len(self._alive) == alive:
                return

    def _hand_out(self, k: int) -> None:
        """Give child ``k`` its next figure, if one is left for it."""
        alive = self._prepared in self._alive
        stem = next_figure(self._queue, self._kept, k == self._prepared, alive)
        if stem is None or k not in self._alive:
            return
        folder, fmt, options = self._job
        if self._send(k, ("draw", self._figures[stem], folder, fmt, options)):
            self._queue.remove(stem)
            self._busy[k] = stem

    def _draw_here(self, problems: list[str]) -> list[Path]:
        """Draw here the figures no child was left for; failures go to ``problems``."""
        from .plots import draw

        left, self._queue = self._queue, []
        result, self._result = self._result, None
        folder, fmt, options = self._job
        written: list[Path] = []
        if result is None:
            return written
        for stem in left:
            try:
                written.append(draw(self._figures[stem], result, folder, fmt, options))
            except Exception as exc:  # any: reported as a child's failure would be
                problems.append(f"{stem}: {type(exc).__name__}: {exc}")
        return written

    def _remove_temporary(self, stem: str) -> None:
        """Remove the temporary file a child died writing (``write_atomic``'s name for it)."""
        folder, fmt, _ = self._job
        for tmp in folder.glob(f".{stem}.{fmt}.*.tmp"):
            tmp.unlink(missing_ok=True)

    def _exit_status(self, k: int) -> str:
        """`` (exit status N)`` of child ``k``, when it is a process this one started."""
        if len(self._processes) == len(self._conns):  # spawned: one each
            process = self._processes[k]
        elif k == 0:  # forked: the first child; the others are its copies
            process = self._processes[0]
        else:
            return ""
        process.join(timeout=1)
        return "" if process.exitcode is None else f" (exit status {process.exitcode})"

    def _send(self, k: int, job: tuple[Any, ...]) -> bool:
        """Send child ``k`` a job; False (and the child counted gone) if its pipe is broken."""
        try:
            self._conns[k].send(job)
        except (BrokenPipeError, ConnectionResetError, OSError):
            self._alive.discard(k)
            return False
        return True

    def close(self) -> None:
        """Stop the children and wait for them (idempotent)."""
        for conn in self._conns:
            conn.close()
        for process in self._processes:
            process.join(timeout=5)
            if process.is_alive():
                process.terminate()
                process.join()

    def cancel(self) -> None:
        """Stop the children now and remove the figures of the last :meth:`submit`.

        For a save that failed: figures drawn beside a ``result.npz`` that was
        not written would describe a result the folder does not hold.
        """
        for process in self._processes:
            if process.is_alive():
                process.terminate()  # the first child takes its copies with it (SIGTERM)
        for process in self._processes:
            process.join()
        for conn in self._conns:
            conn.close()
        folder, fmt, _ = self._job
        for stem in self._order:
            path = folder / f"{stem}.{fmt}"
            with contextlib.suppress(OSError):
                if path.stat().st_mtime >= self._submitted:
                    path.unlink()
            self._remove_temporary(stem)
        self._busy.clear()
        self._queue.clear()

    def __enter__(self) -> FigureWorkers:
        """The workers, already started: the children start in ``__init__``."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Stop and reap the children (:meth:`close`), on an error too, which then propagates."""
        self.close()


def _shared_memory() -> Any:
    """An anonymous mapping the forked children share (None if the system refuses one)."""
    try:
        return mmap.mmap(-1, SHARED_BYTES)
    except (OSError, ValueError):
        return None
