"""Figures and comparison tables of results (dffsm.playback.plots) on synthetic runs."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from plot_helpers import EES, FIGURES, assert_image, synthetic_result  # noqa: E402

from dffsm.exceptions import InvalidOptionError  # noqa: E402
from dffsm.playback import motion, plots  # noqa: E402
from dffsm.playback.errors import OverlayError  # noqa: E402
from dffsm.playback.options import FigureOptions, make_runs, run_color  # noqa: E402
from dffsm.results import Result  # noqa: E402


def test_save_all_writes_every_figure(tmp_path: Path) -> None:
    folder = tmp_path / "figs"
    paths = plots.save_all(synthetic_result(), folder)
    # no jhat_error: the synthetic result names no robot to compute J from
    assert [p.name for p in paths] == [f"{name}.png" for name in FIGURES]
    for p in paths:
        assert p.parent == folder
        assert_image(p)
    # atomic writes leave no temporary files behind
    assert sorted(f.name for f in folder.iterdir()) == sorted(p.name for p in paths)


def test_the_figures_of_a_result_with_and_without_an_observer(tmp_path: Path) -> None:
    with_observer = synthetic_result()
    assert plots.has_observer(with_observer)
    assert plots.figure_names(with_observer) == FIGURES
    without = synthetic_result(controller="ct-pd")
    without.info["outputs"] = []  # computed torque estimates neither delta nor theta
    assert not plots.has_observer(without)
    assert plots.figure_names(without) == [name for name in FIGURES if name != "observer"]
    paths = plots.save_all(without, tmp_path)
    assert [p.stem for p in paths] == plots.figure_names(without)
    assert not (tmp_path / "observer.png").exists()
    # asked for by name, a figure that does not apply is drawn anyway; an unknown one is not
    low = FigureOptions(dpi=60)
    assert_image(plots.draw("observer", without, tmp_path / "named", options=low))
    with pytest.raises(InvalidOptionError, match="'tracking'"):
        plots.draw("nonsense", with_observer, tmp_path)


def test_spatial_result_plots(tmp_path: Path) -> None:
    paths = plots.save_all(synthetic_result(ee_dim=3), tmp_path)
    for p in paths:
        assert_image(p)


def test_single_figures_accept_str_paths(tmp_path: Path) -> None:
    res = synthetic_result()
    out = plots.errors(res, str(tmp_path / "sub" / "e.png"))
    assert out == tmp_path / "sub" / "e.png"
    assert_image(out)


def test_zero_error_is_plotted_on_log_axis(tmp_path: Path) -> None:
    res = synthetic_result()
    res.x = res.x_des.copy()
    assert_image(plots.errors(res, tmp_path / "e.png"))


def _kept(monkeypatch: pytest.MonkeyPatch) -> list[tuple[str, object]]:
    """Keep every figure drawn (its file name and the figure) instead of writing it."""
    kept: list[tuple[str, object]] = []

    def keep(fig: object, path: object, title: object = None, dpi: object = None) -> Path:
        kept.append((Path(str(path)).stem, fig))
        return Path(str(path))

    monkeypatch.setattr(plots, "save_figure", keep)
    monkeypatch.setattr(motion, "save_figure", keep)
    return kept


@pytest.mark.parametrize("ee_dim", [2, 3])
def test_an_overlay_of_two_runs_has_both_in_every_figure(tmp_path, monkeypatch, ee_dim):
    """Each figure holds curves in both runs' colours, and the legends name both labels."""
    first = synthetic_result(ee_dim=ee_dim, rate=3.0)
    second = synthetic_result(ee_dim=ee_dim, controller="pd", rate=0.5, seed=1)
    kept = _kept(monkeypatch)
    plots.save_all([first, second], tmp_path, labels=["fast", "slow"])
    assert [name for name, _ in kept] == FIGURES
    for name, fig in kept:
        colours = {line.get_color() for ax in fig.axes for line in ax.get_lines()}
        assert {run_color(0), run_color(1)} <= colours, name
        legend = " ".join(t.get_text() for ax in fig.axes if ax.get_legend()
                          for t in ax.get_legend().get_texts())  # fmt: skip
        assert "fast" in legend and "slow" in legend, (name, legend)


def _circles_in_yz(apart: float) -> Result:
    """Two 5 cm circles in the y-z plane, ``apart`` [m] apart in y (Baxter's), tracked."""
    res = synthetic_result(ee_dim=3)
    w = 2 * np.pi * 0.3 * res.t
    error = res.x - res.x_des
    for i, side in enumerate((0.5, -0.5)):
        res.x_des[:, 3 * i : 3 * i + 3] = np.column_stack(
            [np.full_like(w, 0.6), side * apart + 0.05 * np.cos(w), 0.2 + 0.05 * np.sin(w)]
        )
    res.x = res.x_des + 0.1 * error
    return res


def test_tracking_draws_a_yz_circle_in_y_z_and_far_apart_paths_each_at_its_scale(monkeypatch):
    """The figure itself: a y-z circle's panel has world y and z axes and draws the path's
    y and z; paths 0.6 m apart get a panel each at their own (5 cm) scale, paths 10 cm
    apart share one; the error is on a log axis; ``plane`` overrides the choice."""
    kept = _kept(monkeypatch)
    res = _circles_in_yz(0.6)
    plots.tracking(res, "unused.png")
    axes = kept[-1][1].axes
    paths = [ax for ax in axes if ax.get_title() in EES]
    assert [ax.get_title() for ax in paths] == EES
    for i, ax in enumerate(paths):
        assert (ax.get_xlabel(), ax.get_ylabel()) == ("y [m]", "z [m]")
        desired = ax.get_lines()[0]
        np.testing.assert_allclose(desired.get_xdata(), res.x_des[:, 3 * i + 1])
        np.testing.assert_allclose(desired.get_ydata(), res.x_des[:, 3 * i + 2])
        assert np.ptp(ax.get_xlim()) < 0.2  # about its own circle, not across both
    assert axes[-1].get_yscale() == "log" and axes[-1].get_ylabel() == "||e|| [m]"
    plots.tracking(_circles_in_yz(0.1), "unused.png")
    (shared,) = [ax for ax in kept[-1][1].axes if ax.get_title() == "paths"]
    assert len(shared.get_lines()) == 2 * 3  # desired, actual and start of each
    plots.tracking(res, "unused.png", FigureOptions(plane="xz"))  # edge on: one place
    (edge_on,) = [ax for ax in kept[-1][1].axes if ax.get_title() == "paths"]
    assert (edge_on.get_xlabel(), edge_on.get_ylabel()) == ("x [m]", "z [m]")
    plots.tracking(res, "unused.png", FigureOptions(plane="3d"))
    assert kept[-1][1].axes[0].name == "3d"


@pytest.mark.parametrize(("n", "panels"), [(6, 3), (14, 15)])
def test_the_observer_has_a_panel_per_arm_or_per_joint_each_with_its_curves(monkeypatch, n, panels):
    """Up to 4 joints an arm: the arm's panel holds all of them; beyond, a panel per joint."""
    res = synthetic_result(n=n)
    kept = _kept(monkeypatch)
    plots.observer(res, "unused.png")
    axes = kept[0][1].axes
    assert len(axes) == panels  # and the error norm's
    per_panel = [len(ax.get_lines()) for ax in axes[1:]]
    expected = [2 * (n // 2)] * 2 if panels == 3 else [2] * n
    assert per_panel == expected  # delta and delta_hat of each joint shown there


def test_overlays_of_other_robots_labels_or_empty_windows_are_refused():
    planar, spatial = synthetic_result(), synthetic_result(ee_dim=3)
    with pytest.raises(OverlayError, match="another robot layout.*2 of 3 rows.*2 of 2 rows"):
        make_runs([planar, spatial], ["p", "s"])
    with pytest.raises(OverlayError, match="2 labels for 1 results"):
        make_runs([planar], ["a", "b"])
    with pytest.raises(OverlayError, match=r"window 7:9 s holds no sample of pd \(0 to 5 s\)"):
        make_runs([synthetic_result(controller="pd")], window=(7.0, 9.0))
    with pytest.raises(OverlayError, match="no result"):
        make_runs([])


@pytest.mark.parametrize(("options", "words"), [
    ({"size": (30.0, 30.0), "dpi": 2400}, "more than 20000 pixels a side"),
    ({"dpi": 2400}, "12 in at 2400 dpi"),
    ({"size": 5}, "give a width and a height"),
    ({"window": 5}, "give a start and a later end"),
    ({"window": (60.0, 20.0)}, "give a start and a later end"),
    ({"style": "poster"}, "'paper-wide'"),
    ({"plane": "diagonal"}, "'path'"),
])  # fmt: skip
def test_figure_options_are_checked_when_made(options, words):
    from dffsm.exceptions import DffsmError

    with pytest.raises(DffsmError, match=words):
        FigureOptions(**options)
    assert FigureOptions(style="paper", dpi=2400).dpi == 2400  # a column's width takes it


def test_a_window_keeps_its_span_only(monkeypatch):
    res = synthetic_result()
    (run,) = make_runs(res, window=(1.0, 2.5))
    assert run.result.t[0] >= 1.0 and run.result.t[-1] <= 2.5
    np.testing.assert_array_equal(run.result.tau, res.tau[(res.t >= 1.0) & (res.t <= 2.5)])
    kept = _kept(monkeypatch)
    plots.errors(res, "unused.png", FigureOptions(window=(1.0, 2.5)))
    (line,) = [ln for ln in kept[0][1].axes[0].get_lines() if ln.get_label() == "a_ee"]
    assert min(line.get_xdata()) >= 1.0 and max(line.get_xdata()) <= 2.5


def _rms_mm(res: Result, i: int, after: bool = False) -> float:
    err = res.x - res.x_des
    d = res.ee_dim
    norm = np.linalg.norm(err[:, i * d : (i + 1) * d], axis=1)
    if after:
        norm = norm[res.t >= res.info["transient"]]
    return float(np.sqrt(np.mean(norm**2)) * 1000.0)


def test_comparison_table() -> None:
    results = {
        "adsc-smdo": synthetic_result(rate=3.0),
        "pd": synthetic_result(controller="pd", rate=0.5, seed=1),
        "ct": synthetic_result(controller="ct", rate=1.0, seed=2),
    }
    md, text = plots.comparison_table(results)

    md_lines = md.strip().splitlines()
    assert md_lines[0].startswith("| controller |")
    assert set(md_lines[1].replace("|", "")) == {"-"}
    assert md_lines[1].startswith("|---|")
    assert len(md_lines) == 2 + len(results)

    rows = list(csv.reader(io.StringIO(text)))
    header, body = rows[0], rows[1:]
    assert header[0] == "controller"
    for ee in EES:
        assert f"rms_{ee} [mm]" in header
        assert f"rms_after_{ee} [mm]" in header
    for col in ("max_tau [N m]", "obs_err_mean [N m]", "rtf"):
        assert col in header
    assert len(header) == 1 + 2 * len(EES) + 3
    assert [r[0] for r in body] == list(results)
    assert all(len(r) == len(header) for r in body)

    for row in body:
        res = results[row[0]]
        cells = dict(zip(header, row, strict=True))
        for i, ee in enumerate(EES):
            expected = _rms_mm(res, i)
            assert float(cells[f"rms_{ee} [mm]"]) == pytest.approx(expected, rel=1e-3)
            expected_after = _rms_mm(res, i, after=True)
            assert float(cells[f"rms_after_{ee} [mm]"]) == pytest.approx(expected_after, rel=1e-3)
        assert float(cells["max_tau [N m]"]) == pytest.approx(np.abs(res.tau).max(), rel=1e-3)
        # the rows of the markdown carry the same cells
        assert any(line.startswith(f"| {row[0]} |") and cells["rtf"] in line for line in md_lines)
