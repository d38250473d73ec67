"""Figures for a paper: file formats, the motion figures, ``||J_hat - J||`` against the model,
``dffsm plot``, the figure processes, labels that fit, figures of the registry's."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from plot_helpers import FIGURES, assert_image, synthetic_result  # noqa: E402

import dffsm  # noqa: E402
from dffsm import registry  # noqa: E402
from dffsm.cli import main  # noqa: E402
from dffsm.exceptions import InvalidOptionError, InvalidParameterError  # noqa: E402
from dffsm.playback import figkit, motion, plots, worker  # noqa: E402
from dffsm.playback.options import PLANES, FigureOptions  # noqa: E402
from dffsm.results import load_result  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
#: Small PNGs, for the tests that only count and name the files.
LOW = FigureOptions(dpi=60)


def _captured(monkeypatch: pytest.MonkeyPatch) -> list[Any]:
    """Keep the figures instead of writing them."""
    figures: list[Any] = []

    def keep(fig: Any, path: Any, title: Any = None, dpi: Any = None) -> Path:
        figures.append(fig)
        return Path(path)

    monkeypatch.setattr(motion, "save_figure", keep)
    return figures


def test_torques_are_grouped_per_arm_from_the_info(monkeypatch: pytest.MonkeyPatch) -> None:
    res = synthetic_result(n=6)
    res.info["joint_names"] = ["a1", "a2", "a3", "a4", "b1", "b2"]
    res.info["arm_joints"] = [[0, 1, 2, 3], [4, 5]]
    figures = _captured(monkeypatch)
    plots.torques(res, "unused.png")
    axes = [ax for ax in figures[0].axes if not ax.get_title().startswith("start")]
    assert [ax.get_title() for ax in axes] == ["arm a_ee", "arm b_ee"]
    assert [ax.get_legend_handles_labels()[1] for ax in axes] == [
        ["a1", "a2", "a3", "a4"],
        ["b1", "b2"],
    ]
    # each line is that joint's torque (through the envelope: its extremes are kept)
    line = axes[1].get_lines()[0]
    assert np.max(line.get_ydata()) == pytest.approx(res.tau[:, 4].max())
    # a record that does not cover the joints (another robot's) is not trusted
    res.info["arm_joints"] = [[0, 1], [2]]
    assert [list(g) for g in figkit.joint_groups(res)] == [[0, 1, 2], [3, 4, 5]]


@pytest.mark.parametrize(
    ("suffix", "magic"), [(".pdf", b"%PDF"), (".svg", b"<?xml"), (".png", b"\x89PNG")]
)
def test_the_suffix_is_the_format(tmp_path: Path, suffix: str, magic: bytes) -> None:
    path = plots.errors(synthetic_result(), tmp_path / f"e{suffix}")
    assert path.read_bytes().startswith(magic)
    if suffix == ".svg":
        assert b"<svg" in path.read_bytes()[:2000]


def test_bad_format_and_dpi_are_refused(tmp_path: Path) -> None:
    with pytest.raises(InvalidOptionError, match="'png', 'pdf', 'svg'") as info:
        plots.errors(synthetic_result(), tmp_path / "e.jpg")
    assert info.value.value == ".jpg"
    with pytest.raises(InvalidParameterError, match="dpi"):
        plots.errors(synthetic_result(), tmp_path / "e.png", FigureOptions(dpi=0))
    with pytest.raises(InvalidOptionError):
        plots.save_all(synthetic_result(), tmp_path, fmt="gif")
    assert not list(tmp_path.iterdir())


def test_dpi_sets_the_pixels(tmp_path: Path) -> None:
    from matplotlib.image import imread

    low = imread(plots.errors(synthetic_result(), tmp_path / "low.png", FigureOptions(dpi=50)))
    high = imread(plots.errors(synthetic_result(), tmp_path / "high.png", FigureOptions(dpi=100)))
    assert high.shape[1] == pytest.approx(2 * low.shape[1], abs=2)


def test_envelope_keeps_each_slice_extremes() -> None:
    rng = np.random.default_rng(3)
    n, buckets = 100_003, 500
    t = np.arange(n) * 1e-3
    y = np.cumsum(rng.standard_normal(n)) + 5 * (rng.random(n) < 1e-4)  # a few spikes
    te, ye = figkit.envelope(t, y, buckets)
    assert len(te) <= 2 * buckets + n // buckets + 2
    assert np.all(np.diff(te) > 0) and te[0] == t[0] and te[-1] == t[-1]
    k = n // buckets
    for b in range(0, buckets, 37):
        inside = (te >= t[b * k]) & (te <= t[(b + 1) * k - 1])
        assert ye[inside].max() == y[b * k : (b + 1) * k].max()
        assert ye[inside].min() == y[b * k : (b + 1) * k].min()
    short = np.arange(10.0)
    assert figkit.envelope(short, short, buckets)[1] is short


def test_motion_figures_of_a_free_flyer(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    res = synthetic_result(ee_dim=3, n=6)
    N = len(res.t)
    yaw = 0.3 * res.t
    q = np.zeros((N, 7 + 6))
    q[:, 2] = 0.5
    q[:, 5], q[:, 6] = np.sin(yaw / 2), np.cos(yaw / 2)  # a turn about z
    start = np.array([0.5, -1.0, 0.0, 0.0, 0.2, 3.0])
    drift = np.outer(res.t, [0, 0, 0, 0, 0, 1e-15])  # round-off
    res.q, res.v, res.momentum = q, np.zeros((N, 12)), start + drift
    figures = _captured(monkeypatch)
    motion.base_pose(res, "unused.png")
    position, orientation = figures[0].axes
    assert orientation.get_legend_handles_labels()[1] == ["roll", "pitch", "yaw"]
    yaw_line = orientation.get_lines()[2]
    assert np.allclose(yaw_line.get_ydata(), np.interp(yaw_line.get_xdata(), res.t, yaw))
    motion.momentum(res, "unused.png")
    linear, angular = figures[1].axes
    assert [ax.get_legend_handles_labels()[1] for ax in figures[1].axes] == [
        ["p_x (start 0.5)", "p_y (start -1)", "p_z (start 0)"],
        ["L_x (start 0)", "L_y (start 0.2)", "L_z (start 3)"],
    ]
    monkeypatch.undo()
    for path in plots.save_all(res, tmp_path):
        assert_image(path)


def _momentum_panels(res: Any, monkeypatch: pytest.MonkeyPatch) -> list[Any]:
    """The momentum figure's two panels (linear, angular), drawn and kept."""
    figures = _captured(monkeypatch)
    motion.momentum(res, "unused.png")
    return list(figures[-1].axes)


def _spatial_momentum(start: list[float], step: list[float]) -> Any:
    """A free-flyer run whose momentum steps by ``step`` at its second sample, then stays."""
    res = synthetic_result(ee_dim=3, n=6)
    N = len(res.t)
    res.q = np.zeros((N, 7 + 6))
    res.q[:, 6] = 1.0  # the base at rest at the origin, the arms' ends 0.8 m off
    res.v = np.zeros((N, 12))
    res.momentum = np.tile(start, (N, 1)) + np.outer(res.t > 0, step)
    return res


def test_momentum_round_off_is_a_flat_line_and_a_real_change_is_to_scale(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Baxter's conserved momentum changed by 8e-11 in its first tick, and autoscaled that
    read as a step at t = 0: within round-off of the momentum's size it is drawn flat,
    on an axis that holds the tolerance, with the change and the tolerance written."""
    start = [0.5, -1.0, 0.0, 0.0, 0.0, 0.0]  # |p0| = 1.1 kg m/s; L0 = 0
    res = _spatial_momentum(start, [3e-10, 0.0, 0.0, 0.0, 0.0, 4e-13])
    linear_tol, angular_tol = motion.momentum_tolerance(res)
    # no robot named: 1 kg; the angular part at the arms' reach from the base (0.8..1.2 m)
    assert linear_tol == pytest.approx(1e-9 * np.hypot(0.5, 1.0))
    reach = max(np.linalg.norm(res.x[:, 3 * i : 3 * i + 3], axis=1).max() for i in range(2))
    assert angular_tol == pytest.approx(1e-9 * motion.UNKNOWN_MASS * 1e-3 * reach)
    linear, angular = _momentum_panels(res, monkeypatch)
    for ax, tol, largest in ((linear, linear_tol, "3e-10"), (angular, angular_tol, "4e-13")):
        assert all(np.all(line.get_ydata() == 0.0) for line in ax.get_lines())  # no step
        low, high = ax.get_ylim()
        assert low <= -tol and high >= tol  # the band round-off lies in is on the axis
        (note,) = [t.get_text() for t in ax.texts]
        assert f"largest change {largest}" in note and f"tolerance {tol:.2g}" in note
    assert [t.get_text() for t in linear.get_legend().get_texts()][:2] == [
        "p_x (start 0.5)", "p_y (start -1)",
    ]  # fmt: skip
    # a change that is not round-off (1e-6 of |p0|, in the linear part only) is drawn to scale
    res = _spatial_momentum(start, [1.1e-6, -0.4e-6, 0.0, 0.0, 0.0, 4e-13])
    linear, angular = _momentum_panels(res, monkeypatch)
    p_x = linear.get_lines()[0]
    assert np.allclose(p_x.get_ydata(), np.interp(p_x.get_xdata(), res.t, 1.1e-6 * (res.t > 0)))
    assert linear.get_ylim() == pytest.approx((-1.21e-6, 1.21e-6))
    assert not linear.texts and len(angular.texts) == 1  # the angular part is still flat


def test_the_momentum_tolerance_takes_the_robots_mass(short_run: Path) -> None:
    """At zero momentum the tolerance is the plant's mass at 1 mm/s, not the momentum's."""
    from dffsm.playback.robot import robot_for_result

    result = load_result(short_run)
    mass = robot_for_result(result).total_mass  # the plant's: its masses 10 % up
    assert motion.robot_mass(result) == pytest.approx(mass)
    result.momentum = np.zeros_like(result.momentum)
    assert motion.momentum_tolerance(result)[0] == pytest.approx(1e-9 * mass * 1e-3)
    del result.info["scenario"]  # no robot to rebuild: 1 kg
    assert motion.momentum_tolerance(result)[0] == pytest.approx(1e-12)


@pytest.fixture(scope="module")
def short_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 50 ms paper run, written by `dffsm run` (figures from the two figure processes)."""
    out = tmp_path_factory.mktemp("run")
    status = main(
        [
            "run",
            str(ROOT / "sims" / "paper.toml"),
            "--out",
            str(out),
            "--duration",
            "0.05",
            "--quiet",
            "--timings",
        ]
    )
    assert status == 0
    return out


def test_run_draws_every_figure(short_run: Path, capsys: pytest.CaptureFixture[str]) -> None:
    result = load_result(short_run)
    names = plots.figure_names(result)
    assert names[-1] == "jhat_error"
    for name in names:
        assert_image(short_run / f"{name}.png")
    assert result.info["arm_joints"] == [[0, 1, 2], [3, 4, 5]]


def test_jhat_error_against_the_model(short_run: Path) -> None:
    result = load_result(short_run)
    nominal = motion.prepare(result.info["scenario"])
    t, err = motion.jhat_error_series(result, samples=7)
    assert len(t) == 7 and np.all(err >= 0)
    # by hand at one tick: the controller's J_hat at the logged estimate, the plant's J
    from dffsm.playback.robot import plant_robot

    plant = plant_robot(result, nominal)
    k = len(result.t) - 1
    J = plant.reduced_dynamics(result.q[k], np.zeros(plant.n)).J
    expected = np.linalg.norm(nominal.J_hat(result.q[k], result.theta_hat[k]) - J)
    assert err[-1] == pytest.approx(expected, rel=1e-12)
    # at the plant's own parameters the estimate is exact (the scales are uniform)
    result.theta_hat = np.tile(plant.kinematic_parameters(), (len(result.t), 1))
    assert motion.jhat_error_series(result, samples=5)[1].max() < 1e-9


def test_plot_redraws_a_saved_result(
    short_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert (
        main(
            [
                "plot",
                str(short_run),
                "--out",
                str(tmp_path),
                "--format",
                "svg",
                "--only",
                "base,torques",
            ]
        )
        == 0
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["base.svg", "torques.svg"]
    assert "wrote torques.svg, base.svg" in capsys.readouterr().out
    assert main(["plot", str(short_run), "--only", "nonsense"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "'nonsense'" in err and "'jhat_error'" in err
    assert main(["plot", str(tmp_path)]) == 2  # no result there
    assert "result.npz is missing" in capsys.readouterr().err


def test_plot_overlays_saved_results_in_a_window_and_a_style(
    short_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "both"
    argv = ["plot", str(short_run), str(short_run), "--labels", "first,second", "--window",
            "0.01:", "--style", "paper", "--format", "pdf", "--only", "errors,tracking",
            "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    written = sorted(p.name for p in out.iterdir())
    assert written == ["errors.pdf", "tracking.pdf"]
    data = (out / "errors.pdf").read_bytes()
    assert b"/FontFile2" in data and b"Type3" not in data  # TrueType fonts, embedded
    bad = {
        ("--window", "0.04:0.01"): "window=(0.04, 0.01)",
        ("--window", "soon"): "give two numbers as START:END",
        ("--window", "5:9"): "holds no sample",
        ("--labels", "one"): "1 labels for 2 results",
        ("--size", "0,2"): "size=(0.0, 2.0)",
        ("--plane", "3d"): "planar task's",
    }
    for (option, value), words in bad.items():
        argv = ["plot", str(short_run), str(short_run), "--out", str(tmp_path / "bad"),
                option, value]  # fmt: skip
        assert main(argv) == 2, option
        err = capsys.readouterr().err
        assert words in err and err.count("\n") == 1, (option, err)
    assert main(["plot", str(short_run), str(short_run)]) == 2
    assert "needs --out" in capsys.readouterr().err
    assert not (tmp_path / "bad").exists() or not any((tmp_path / "bad").iterdir())


STEMS = [*FIGURES, "jhat_error"]


def test_figures_are_handed_out_costliest_first() -> None:
    entries = [registry.FIGURES[s] for s in STEMS]
    order = worker.by_cost(entries)
    assert sorted(order) == sorted(STEMS)
    costs = [registry.FIGURES[s].cost for s in order]
    assert costs == sorted(costs, reverse=True)
    # jhat_error, costly mostly for building its robot, goes to the child that built it
    # during the loop, which takes it first; another child only if that one is gone
    kept = order[0]
    assert kept == "jhat_error"
    assert worker.next_figure(order, kept, prepared=True, prepared_alive=True) == "jhat_error"
    assert worker.next_figure(order, kept, prepared=False, prepared_alive=True) == order[1]
    assert worker.next_figure([kept], kept, prepared=False, prepared_alive=True) is None
    assert worker.next_figure([kept], kept, prepared=False, prepared_alive=False) == kept
    assert worker.next_figure([], kept, prepared=True, prepared_alive=True) is None
    # the order is the costs', not the names': a costlier figure is kept instead
    costly = registry.FigureEntry("costly", "plugins.figures:estimate", "", cost=5.0)
    order = worker.by_cost([*entries, costly])
    assert order[:2] == ["costly", "jhat_error"]
    assert worker.next_figure(order, "costly", prepared=False, prepared_alive=True) == "jhat_error"
    # with no figure kept (nothing to prepare for) every child takes the costliest left
    assert worker.next_figure(order, None, prepared=False, prepared_alive=True) == "costly"


@pytest.mark.parametrize("shared_bytes", [worker.SHARED_BYTES, 1024], ids=["shared", "file"])
def test_the_children_get_the_result_whole(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, shared_bytes: int
) -> None:
    """Through shared memory, drawn while it is saved; too big for it, read back from its file."""
    import mmap

    monkeypatch.setattr(worker, "SHARED_BYTES", shared_bytes)
    res = synthetic_result()
    fits = worker._handoff(res, tmp_path, mmap.mmap(-1, shared_bytes)) is not None
    assert fits == (shared_bytes > 1024)
    folder = tmp_path / "children"
    seen: list[bool] = []

    def save() -> list[Path]:
        seen.append((folder / "result.npz").exists())
        return res.save(folder)

    with worker.FigureWorkers(2) as workers:
        assert [p.name for p in workers.submit(res, folder, "png", LOW, save)] == [
            "result.npz",
            "summary.json",
        ]
        with pytest.raises(dffsm.DffsmError, match="wait"):
            workers.submit(res, folder, "png", LOW, save)
        written = workers.wait()
    assert seen == [False] and [p.stem for p in written] == plots.figure_names(res)
    # the same bytes as drawn here: nothing was lost or reordered on the way
    for p in plots.save_all(res, tmp_path / "here", options=LOW):
        assert (folder / p.name).read_bytes() == p.read_bytes(), p.name


def test_a_figure_process_that_dies_is_named_and_the_rest_are_drawn(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import os

    def die(*args: Any, **kwargs: Any) -> None:
        os._exit(3)

    monkeypatch.setattr(plots, "errors", die)  # the children are forked with it
    res = synthetic_result()
    with worker.FigureWorkers(2) as workers:
        workers.submit(res, tmp_path, "png", LOW, lambda: [])
        with pytest.raises(dffsm.DffsmError, match="errors: its figure process died"):
            workers.wait()
    drawn = sorted(p.stem for p in tmp_path.glob("*.png"))
    assert drawn == sorted(set(plots.figure_names(res)) - {"errors"})


def test_a_failing_figure_process_is_a_clean_error(tmp_path: Path) -> None:
    res = synthetic_result()
    res.info["arm_joints"] = "not a list"  # harmless: ignored
    with worker.FigureWorkers(2) as workers:
        workers.submit(res, tmp_path / "ok", "png", LOW, lambda: res.save(tmp_path / "ok"))
        assert [p.stem for p in workers.wait()] == plots.figure_names(res)
        res.info["scenario"] = {"robot": {"path": "no/such.urdf"}}
        res.info["outputs"] = ["theta_hat"]
        workers.submit(res, tmp_path / "bad", "png", LOW, lambda: res.save(tmp_path / "bad"))
        with pytest.raises(dffsm.DffsmError, match="no/such.urdf"):
            workers.wait()


def test_a_child_that_dies_with_its_jobs_unread_is_named(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The pipe of a child that died with jobs in it resets instead of ending: the same news."""
    import os
    import time

    def crash(scenario: Any) -> None:
        time.sleep(0.5)  # the result and a figure are in its pipe by now
        os._exit(9)

    monkeypatch.setattr(motion, "prepare", crash)
    res = synthetic_result()
    with worker.FigureWorkers(2) as workers:
        workers.prepare({"robot": {"path": "paper"}})
        workers.submit(res, tmp_path, "png", LOW, lambda: [])
        with pytest.raises(dffsm.DffsmError, match="tracking: its figure process died"):
            workers.wait()
    drawn = sorted(p.stem for p in tmp_path.glob("*.png"))
    assert drawn == sorted(set(plots.figure_names(res)) - {"tracking"})


def test_figures_no_child_is_left_for_are_drawn_here(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import os

    monkeypatch.setattr(worker, "_warm_up", lambda: os._exit(5))  # before it forks the other
    res = synthetic_result()
    with worker.FigureWorkers(2) as workers:
        workers._processes[0].join(timeout=30)
        assert workers._processes[0].exitcode == 5
        workers.submit(res, tmp_path, "png", LOW, lambda: [])
        written = workers.wait()
    assert [p.stem for p in written] == plots.figure_names(res)
    assert all(p.stat().st_size > 0 for p in written)


def _long_names(res: Any) -> Any:
    res.info["joint_names"] = [f"{a}_long_manipulator_joint_{j}" for a in "ab" for j in range(7)]
    res.info["end_effectors"] = ["left_arm_tool_flange", "right_arm_tool_flange"]
    return res


LAYOUTS = {
    "as made": lambda r: r,
    # millimetres about a metre, and a tenth of one: long tick labels, offset texts
    "mm about 1 m": lambda r: _scaled(r, 1e-3, 0.98),
    "0.1 mm about 1.2 m": lambda r: _scaled(r, 1e-4, 1.2345),
    "a kilometre off": lambda r: _scaled(r, 300.0, -1200.0),
    "7 joints, long names": _long_names,
    "a pose task": lambda r: _posed(r),
    # Baxter's: 5 cm circles in the y-z plane 0.6 m apart, a few cm of x (crowded 3-D ticks)
    "circles in y-z": lambda r: _upright(r),
}


def _posed(res: Any) -> Any:
    """The result as a pose task's: turning rotations, the actual one settling onto them."""
    import pinocchio as pin

    n = len(res.t)
    res.R_des = np.array([[pin.exp3(np.array([0.0, 0.3 * t, 0.1 * t + e])) for e in (0.0, 1.0)]
                          for t in res.t])  # fmt: skip
    tilt = [pin.exp3(np.array([0.05, -0.02, 0.03]) * np.exp(-2.0 * t)) for t in res.t]
    res.R = np.array([[tilt[k] @ res.R_des[k, e] for e in range(2)] for k in range(n)])
    return res


def _scaled(res: Any, scale: float, offset: float) -> Any:
    res.x, res.x_des = offset + scale * res.x, offset + scale * res.x_des
    res.tau = res.tau * scale * 1e3
    return res


def _upright(res: Any) -> Any:
    """Circles of 5 cm in the y-z plane, at y = +-0.3 m, drifting 4 cm in x (Baxter's)."""
    t, error = res.t, res.x - res.x_des
    w = 2 * np.pi * 0.3 * t
    for i, side in enumerate((1.0, -1.0)):
        res.x_des[:, 3 * i : 3 * i + 3] = np.column_stack(
            [0.62 - 0.008 * t, side * 0.3 + 0.05 * np.cos(w), 0.15 + 0.05 * np.sin(w)]
        )
    res.x = res.x_des + error
    return res


def _drawn_texts(fig: Any, renderer: Any) -> list[tuple[int, str, Any]]:
    """``(panel, text, box)`` of every visible label and legend of a drawn figure (panel -1:
    the figure's), a 3-D panel's z labels included."""
    out = [(-1, t.get_text(), t.get_window_extent(renderer)) for t in fig.texts if t.get_text()]
    for i, ax in enumerate(fig.axes):
        box = ax.get_window_extent(renderer)
        axes_3d = hasattr(ax, "zaxis")

        def inside(t: Any, horizontal: bool, box: Any = box) -> bool:
            # a tick beyond the view is made but not drawn
            bb = t.get_window_extent(renderer)
            lo, hi = (
                ((bb.x0 + bb.x1) / 2, box.intervalx)
                if horizontal
                else ((bb.y0 + bb.y1) / 2, box.intervaly)
            )
            return hi[0] - 1 <= lo <= hi[1] + 1

        def in_view(axis: Any) -> list[Any]:
            # a 3-D axis draws the ticks within its view interval, placed as drawn (asking
            # for its tick labels would place them again, as a flat axis's)
            lo, hi = sorted(axis.get_view_interval())
            ticks = axis.majorTicks[: len(axis.get_majorticklocs())]
            return [tick.label1 for tick in ticks if lo <= tick.get_loc() <= hi]

        if axes_3d:
            shown = [t for axis in (ax.xaxis, ax.yaxis, ax.zaxis) for t in in_view(axis)]
            shown += [ax.zaxis.label]
        else:
            shown = [t for t in ax.get_xticklabels() if inside(t, True)]
            shown += [t for t in ax.get_yticklabels() if inside(t, False)]
            shown += [ax.xaxis.get_offset_text(), ax.yaxis.get_offset_text()]
        shown += [ax.xaxis.label, ax.yaxis.label, ax.title, *ax.texts]
        out += [
            (i, t.get_text(), t.get_window_extent(renderer))
            for t in shown
            if t.get_visible() and t.get_text()
        ]
        legend = ax.get_legend()
        if legend is not None and legend.get_visible():
            out.append((i, "legend", legend.get_window_extent(renderer)))
    return out


@dataclass(frozen=True)
class Look:
    """How a layout is drawn: two runs overlaid or one, the options, the figures (all)."""

    overlay: bool = False
    options: dict[str, Any] = field(default_factory=dict)
    only: tuple[str, ...] | None = None


#: ``dffsm plot``'s looks: the styles, an overlay, each ``--plane`` (tracking is the one
#: figure it changes), a ``--size`` and a ``--window``.
LOOK = {
    "screen": Look(),
    "paper": Look(options={"style": "paper"}),
    "paper-wide": Look(options={"style": "paper-wide"}),
    "overlay": Look(overlay=True),
    **{f"plane {p}": Look(options={"plane": p}, only=("tracking",)) for p in PLANES[1:]},
    # what `dffsm plot bx bx2 --plane 3d --style paper-wide` drew on Baxter
    "3d, overlay, paper-wide": Look(True, {"plane": "3d", "style": "paper-wide"}, ("tracking",)),
    "plane path, paper": Look(options={"plane": "path", "style": "paper"}, only=("tracking",)),
    "size 8x6": Look(options={"size": (8.0, 6.0)}),
    # the figures of two panels, narrower than their titles
    "size 5x4": Look(options={"size": (5.0, 4.0)}, only=("momentum", "base", "errors")),
    "size 7.16x5, paper-wide, overlay": Look(True, {"size": (7.16, 5.0), "style": "paper-wide"}),
    "window 1.5:4, overlay": Look(True, {"window": (1.5, 4.0)}),
}

#: The looks the layouts are checked in: every layout on screen, and the paper styles and
#: an overlay (its panels per joint) on the plainest and the most crowded layout; the planes
#: on the plainest and on Baxter's, sizes and a window on the plainest and the most crowded
#: (three of them in the default suite, cheap ones: one to three figures each).
LOOKS = [(case, "screen") for case in LAYOUTS if case != "circles in y-z"] + [
    ("as made", "paper"), ("7 joints, long names", "paper"), ("7 joints, long names", "overlay"),
    ("circles in y-z", "3d, overlay, paper-wide"), ("circles in y-z", "plane path, paper"),
    ("as made", "size 5x4"),
    pytest.param("a pose task", "overlay", marks=pytest.mark.slow),
    pytest.param("as made", "paper-wide", marks=pytest.mark.slow),
    pytest.param("as made", "overlay", marks=pytest.mark.slow),
    pytest.param("circles in y-z", "screen", marks=pytest.mark.slow),
    *[pytest.param(case, f"plane {p}", marks=pytest.mark.slow)
      for case in ("as made", "circles in y-z") for p in PLANES[1:]],
    *[pytest.param(case, look, marks=pytest.mark.slow)
      for case in ("as made", "7 joints, long names")
      for look in ("size 8x6", "size 7.16x5, paper-wide, overlay", "window 1.5:4, overlay")],
]  # fmt: skip


@pytest.mark.parametrize(("case", "look"), LOOKS)
def test_no_label_runs_into_another_panel_or_off_the_figure(
    case: str, look: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The fixed margins widen for long tick labels and offset texts (what tight_layout did),
    and shrink with a paper style's fonts without labels running into each other; no legend
    covers a label, and no label another of its own panel (a 3-D panel's ticks)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figures: list[Any] = []
    save = Figure.savefig

    def keep(fig: Any, *args: Any, **kwargs: Any) -> Any:
        figures.append(fig)
        return save(fig, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", keep)
    how = LOOK[look]
    res = LAYOUTS[case](synthetic_result(ee_dim=3, n=14))
    results = [res]
    if how.overlay:
        other = LAYOUTS[case](synthetic_result(ee_dim=3, n=14, rate=0.5, seed=1))
        results.append(other)
    options = FigureOptions(dpi=60, **how.options)
    plots.save_all(results, tmp_path, options=options, only=how.only)
    assert len(figures) == len(how.only or plots.figure_names(res))
    problems = []
    for fig in figures:
        FigureCanvasAgg(fig).draw()
        renderer, frame = fig.canvas.get_renderer(), fig.bbox
        name = fig.get_suptitle() or next((a.get_title() for a in fig.axes if a.get_title()), "")
        name = f"{name} ({fig.axes[0].get_ylabel()})"
        texts = _drawn_texts(fig, renderer)
        for a, (i, text, bb) in enumerate(texts):
            if bb.x0 < frame.x0 or bb.x1 > frame.x1 or bb.y0 < frame.y0 or bb.y1 > frame.y1:
                problems.append(f"{name}: {text!r} leaves the figure")
            for j, other in enumerate(fig.axes):
                if j != i and bb.overlaps(other.get_window_extent(renderer)):
                    problems.append(f"{name}: {text!r} of panel {i} runs into panel {j}")
            for j, other_text, other_bb in texts[a + 1 :]:
                if bb.overlaps(other_bb):
                    problems.append(f"{name}: {text!r} of panel {i} over {other_text!r} of {j}")
    assert not problems, problems


def _both_runs_in_every_figure(kept: list[Any], labels: tuple[str, str]) -> None:
    """Each kept figure has curves in both runs' colours, and its legends name both."""
    from dffsm.playback.options import run_color

    for fig in kept:
        colours = {line.get_color() for ax in fig.axes for line in ax.get_lines()}
        assert {run_color(0), run_color(1)} <= colours, fig.axes[0].get_ylabel()
        legend = " ".join(t.get_text() for ax in fig.axes if ax.get_legend()
                          for t in ax.get_legend().get_texts())  # fmt: skip
        assert all(label in legend for label in labels), legend


def test_an_overlay_of_pose_runs_in_3d_has_both_in_every_figure(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The figures the plain overlay test does not reach: orientation, and 3-D paths."""
    figures = _captured(monkeypatch)
    monkeypatch.setattr(plots, "save_figure", motion.save_figure)
    first = _posed(synthetic_result(ee_dim=3, rate=3.0))
    second = _posed(synthetic_result(ee_dim=3, controller="pd", rate=0.5, seed=1))
    options = FigureOptions(plane="3d")
    plots.save_all([first, second], tmp_path, options=options, labels=["fast", "slow"])
    assert len(figures) == len(FIGURES) + 1  # and orientation
    assert figures[0].axes[0].name == "3d"
    _both_runs_in_every_figure(figures, ("fast", "slow"))


def test_an_overlay_has_both_runs_kinematic_errors(
    short_run: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    figures = _captured(monkeypatch)
    first, second = load_result(short_run), load_result(short_run)
    second.theta_hat = 0.9 * second.theta_hat
    plots.save_all([first, second], tmp_path, only=["jhat_error"], labels=["as run", "off"])
    (fig,) = figures
    _both_runs_in_every_figure(figures, ("as run", "off"))
    as_run, off = fig.axes[0].get_lines()[:2]
    assert not np.allclose(as_run.get_ydata(), off.get_ydata())  # each run's own error


DEMO = "demo"


@contextmanager
def _demo_registered(cost: float = 0.2) -> Iterator[registry.FigureEntry]:
    """The figure of tests/plugins/figures.py registered as ``demo`` (removed after)."""
    from plugins import figures as demo

    entry = registry.FigureEntry(
        DEMO,
        "plugins.figures:estimate",
        "the kinematic estimate over time",
        applies="plugins.figures:has_estimate",
        cost=cost,
    )
    registry.FIGURES.add(entry)
    demo.DRAWN.clear()
    try:
        yield entry
    finally:
        registry.FIGURES.remove(DEMO)
        demo.DRAWN.clear()


@pytest.fixture
def demo_figure() -> Iterator[registry.FigureEntry]:
    with _demo_registered() as entry:
        yield entry


def _estimating(res: Any) -> Any:
    """The result with a moving estimate of 4 kinematic parameters."""
    res.theta_hat = np.outer(np.linspace(0.0, 1.0, len(res.t)), [0.5, 0.7, 0.4, 0.6])
    return res


def test_save_all_draws_a_registered_figure_where_it_applies(
    tmp_path: Path, demo_figure: registry.FigureEntry
) -> None:
    from plugins.figures import DRAWN

    res = _estimating(synthetic_result())
    assert plots.figure_names(res) == [*FIGURES, DEMO]  # registry order: the new one last
    paths = plots.save_all(res, tmp_path / "with")
    assert [p.name for p in paths] == [f"{name}.png" for name in [*FIGURES, DEMO]]
    assert_image(tmp_path / "with" / "demo.png")
    assert DRAWN == [(tmp_path / "with" / "demo.png", 4)]
    assert [p.name for p in plots.save_all(res, tmp_path / "only", only=[DEMO])] == ["demo.png"]
    # a controller that estimates no theta_k: the figure's test says no, and it is not drawn
    res.info["outputs"] = ["delta_hat"]
    assert plots.figure_names(res) == FIGURES
    assert [p.stem for p in plots.save_all(res, tmp_path / "without")] == FIGURES
    assert not (tmp_path / "without" / "demo.png").exists()
    assert len(DRAWN) == 2
    # unregistered, it is drawn for no result
    registry.FIGURES.remove(DEMO)
    try:
        res.info["outputs"] = ["delta_hat", "theta_hat"]
        assert plots.figure_names(res) == FIGURES
        with pytest.raises(InvalidOptionError, match="'demo'"):
            plots.draw(DEMO, res, tmp_path / "gone")
    finally:
        registry.FIGURES.add(demo_figure)


def test_run_and_plot_draw_a_registered_figure(
    tmp_path: Path, demo_figure: registry.FigureEntry, capsys: pytest.CaptureFixture[str]
) -> None:
    from plugins.figures import DRAWN

    out = tmp_path / "run"
    scenario = str(ROOT / "sims" / "paper.toml")
    assert main(["run", scenario, "--out", str(out), "--duration", "0.02", "--quiet"]) == 0
    assert "demo.png" in capsys.readouterr().out
    result = load_result(out)
    names = plots.figure_names(result)
    assert names[-2:] == ["jhat_error", DEMO]
    for name in names:
        assert_image(out / f"{name}.png")
    assert DRAWN == []  # drawn by a figure process, not by this one
    # dffsm plot redraws it, here
    again = tmp_path / "again"
    assert main(["plot", str(out), "--out", str(again), "--only", "demo,errors"]) == 0
    assert "wrote errors.png, demo.png" in capsys.readouterr().out
    assert sorted(p.name for p in again.iterdir()) == ["demo.png", "errors.png"]
    assert DRAWN == [(again / "demo.png", result.theta_hat.shape[1])]
    assert main(["plot", str(out), "--only", "nonsense"]) == 2
    assert "'demo'" in capsys.readouterr().err  # among the figures offered
    # a saved result the figure does not apply to: not drawn, and not offered
    res = synthetic_result()
    res.info["outputs"] = ["delta_hat"]
    res.save(tmp_path / "no_estimate")
    assert main(["plot", str(tmp_path / "no_estimate"), "--dpi", "50"]) == 0
    assert "demo" not in capsys.readouterr().out
    assert not (tmp_path / "no_estimate" / "demo.png").exists()
    assert main(["plot", str(tmp_path / "no_estimate"), "--only", "demo"]) == 2
    err = capsys.readouterr().err
    assert "'demo'" in err and "'observer'" in err and "'demo', " not in err
    assert len(DRAWN) == 1


def test_the_figure_processes_draw_a_figure_registered_after_they_started(
    tmp_path: Path,
) -> None:
    """Each job carries its entry: a child need not have the figure in its registry."""
    res = _estimating(synthetic_result())
    with worker.FigureWorkers(2) as workers:
        # the costliest: kept for the child that prepared, whatever its name
        with _demo_registered(cost=5.0):
            workers.submit(res, tmp_path, "png", LOW, lambda: [])
            written = workers.wait()
    assert [p.stem for p in written] == [*FIGURES, DEMO]
    assert_image(tmp_path / "demo.png")


def _descendants(pid: int) -> list[int]:
    out: list[int] = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        for child in (task / "children").read_text().split():
            out += [int(child), *_descendants(int(child))]
    return out


def _stopped(pid: int) -> bool:
    """Gone, or a zombie no one has reaped yet (it draws nothing)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return True
    return "State:\tZ" in status


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs /proc")
def test_figure_processes_die_with_a_killed_run(tmp_path: Path) -> None:
    """SIGKILL on `dffsm run`: its figure processes stop too, writing nothing after it."""
    import signal
    import subprocess
    import sys
    import time

    root = Path(__file__).resolve().parents[2]
    proc = subprocess.Popen(
        [sys.executable, "-m", "dffsm.cli", "run", str(root / "sims" / "paper.toml"),
         "--duration", "30", "--out", str(tmp_path / "out"), "--quiet"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    out = tmp_path / "out"
    deadline = time.monotonic() + 120
    children: list[int] = []
    # the arrays are saved while the figures are drawn: kill it then, mid-drawing
    while not (out / "result.npz").exists() and time.monotonic() < deadline:
        children = _descendants(proc.pid) or children
        time.sleep(0.01)
    assert len(children) >= 2, "the run started no figure processes"
    proc.send_signal(signal.SIGKILL)
    killed = time.time()
    proc.wait()
    deadline = time.monotonic() + 10
    while not all(_stopped(c) for c in children) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert all(_stopped(c) for c in children)
    time.sleep(1.0)  # a figure still being drawn would land now
    late = [p.name for p in out.glob("*.png") if p.stat().st_mtime > killed + 0.1]
    assert late == [], f"figures written after the run was killed: {late}"
