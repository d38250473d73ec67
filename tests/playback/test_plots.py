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
from dffsm.playback import plots  # noqa: E402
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
    assert_image(plots.draw("observer", without, tmp_path / "named", dpi=60))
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


def test_compare_errors(tmp_path: Path) -> None:
    results = {
        "adsc-smdo": synthetic_result(rate=3.0),
        "pd": synthetic_result(controller="pd", rate=0.5, seed=1),
    }
    assert_image(plots.compare_errors(results, tmp_path / "cmp.png"))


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


def test_compare_errors_needs_results(tmp_path: Path) -> None:
    from dffsm.exceptions import DffsmError

    with pytest.raises(DffsmError):
        plots.compare_errors({}, tmp_path / "x.png")
