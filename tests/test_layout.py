"""Where compiled code is cached, and the kernels composed for a run."""


def test_compiled_code_is_cached_per_version_of_the_sources(tmp_path, monkeypatch):
    """numba's cache and the composed kernels live under a digest of the package's sources."""
    import numba

    from dffsm import _cache
    from dffsm.simulation.fused import compose

    assert _cache.package_digest()[:16] in numba.config.CACHE_DIR
    monkeypatch.setenv("DFFSM_CACHE_DIR", str(tmp_path / "cache"))
    assert compose.cache_dir() == tmp_path / "cache" / "fused"
    monkeypatch.setenv("DFFSM_CACHE_DIR", "/proc/no-such-place")  # not writable: the next one
    assert compose.cache_dir().is_dir()


def test_composed_kernels_are_written_once_per_pair_of_steps(tmp_path, monkeypatch):
    from dffsm.control.controllers.adsc import adsc_compiled_step
    from dffsm.control.controllers.ct_pd import ct_pd_compiled_step
    from dffsm.control.observers.smdo import smdo_compiled_step
    from dffsm.simulation.fused import compose

    monkeypatch.setenv("DFFSM_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(compose, "_LOADED", {})
    a = compose.control_kernel(adsc_compiled_step, smdo_compiled_step, ("R",))
    files = sorted((tmp_path / "fused").glob("*.py"))
    stamp = files[0].stat().st_mtime_ns
    monkeypatch.setattr(compose, "_LOADED", {})
    assert compose.control_kernel(adsc_compiled_step, smdo_compiled_step, ("R",)) is not a
    assert sorted((tmp_path / "fused").glob("*.py")) == files  # the same file, not rewritten
    assert files[0].stat().st_mtime_ns == stamp
    compose.control_kernel(ct_pd_compiled_step, None, ("J",))
    compose.control_kernel(adsc_compiled_step, None, ("R",))
    assert len(list((tmp_path / "fused").glob("*.py"))) == 3
    text = files[0].read_text()
    assert "Do not edit" in text and "observer_step(" in text
