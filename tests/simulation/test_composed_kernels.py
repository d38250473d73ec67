"""The fused loop's composed kernels: one generated module per pair of forms, written once."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _layouts():
    import dffsm
    from dffsm.control.forms import FormLayout
    from dffsm.simulation import build

    setup = build(dffsm.load_scenario(ROOT / "sims/paper.toml"))
    ctrl = setup.controller
    ct_pd = build(dffsm.load_scenario(ROOT / "sims/paper.toml").with_control(controller="ct-pd"))
    return (
        FormLayout("AdscController", ctrl.compiled()),
        FormLayout("SlidingModeObserver", ctrl.observer.compiled()),
        FormLayout("ComputedTorquePD", ct_pd.controller.compiled()),
    )


def test_composed_kernels_are_written_once_per_pair_of_forms(tmp_path, monkeypatch):
    from dffsm import _codegen
    from dffsm.simulation.fused import compose

    adsc, smdo, ct_pd = _layouts()
    monkeypatch.setenv("DFFSM_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(_codegen, "_LOADED", {})
    a = compose.control_kernel(adsc, smdo)
    files = sorted((tmp_path / "generated").glob("*.py"))
    stamp = files[0].stat().st_mtime_ns
    monkeypatch.setattr(_codegen, "_LOADED", {})
    assert compose.control_kernel(adsc, smdo) is not a
    assert sorted((tmp_path / "generated").glob("*.py")) == files  # the same file, not rewritten
    assert files[0].stat().st_mtime_ns == stamp
    compose.control_kernel(ct_pd, None)
    compose.control_kernel(adsc, None)
    assert len(list((tmp_path / "generated").glob("*.py"))) == 3
    text = files[0].read_text()
    assert "Do not edit" in text and "observer_step(" in text
