# Quick start: `make demo` (the paper scenario) and `make test`.
# Both create .venv with python3 and install dffsm in it on first use.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
DOCS_STAMP := $(VENV)/.installed-docs
MKDOCS_FLAGS ?=

.PHONY: demo test test-slow fuzz lint docs bench figures adaptation sweep-tuned clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/dffsm run sims/paper.toml --out out/paper

test: $(STAMP)
	$(BIN)/python -m pytest

# The slow tests: the browser, Dask, signals, the benchmark, long runs (CI runs them too).
test-slow: $(STAMP)
	$(BIN)/python -m pytest -m slow

# The failure fuzzer on CI's small fixed budget (about 4 minutes here): misbehaving plug-ins,
# two writers on one folder, kills at every phase of a save, corrupt result and sweep folders.
# Nonzero exit on any traceback, hang or half folder. FUZZ_CASES=100 for a longer hunt.
# The budget is the largest family's number of kinds (corrupt folders: 28), so CI takes each once.
FUZZ_CASES ?= 28
fuzz: $(STAMP)
	$(BIN)/python benchmarks/fuzz_failures.py --seed 0 --cases $(FUZZ_CASES)
	$(BIN)/python benchmarks/fuzz_inputs.py --seed 0 --scenarios 300 --robots 40

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/mypy

# The documentation site (mkdocs.yml) into site/; `make docs MKDOCS_FLAGS=--strict`, as CI runs
# it, fails on any warning (a broken link or anchor, a page out of the nav, a bad docstring).
# The docs extra has its own stamp: the docs need neither the test tools nor `make test` first.
# The two variables silence mkdocs-material's and a plugin's notices about MkDocs 2, which say
# nothing about this site.
$(DOCS_STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[docs]'
	touch $(DOCS_STAMP)

docs: $(DOCS_STAMP)
	NO_MKDOCS_2_WARNING=1 DISABLE_MKDOCS_2_WARNING=true $(BIN)/mkdocs build $(MKDOCS_FLAGS)

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_model.py
	$(BIN)/python benchmarks/bench_run.py
	$(BIN)/dffsm bench --json out/bench.json --plugin examples/task_pd_compiled.toml

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache site

# The README's figures (drawn in the paper-wide style) and comparison tables (60 s runs under
# three controllers), and the momentum study (error against L_z, four controllers).
figures: $(STAMP)
	$(BIN)/dffsm compare sims/paper.toml --controllers adsc-smdo,adsc,ct-pd --out out/compare-paper --quiet
	$(BIN)/dffsm compare sims/paper_tuned.toml --controllers adsc-smdo,adsc-smdo-fixed,adsc,ct-pd --out out/compare-tuned --quiet
	$(BIN)/dffsm sweep sims/sweep_momentum.toml --out out/sweep-momentum --quiet
	$(BIN)/dffsm plot out/compare-paper/adsc-smdo --only tracking --style paper-wide --dpi 150 --out out/readme
	cp out/readme/tracking.png docs/assets/tracking.png

# theta_hat and ||J_hat - J|| over the tuned run, with the adaptation and without (issue 14).
adaptation: $(STAMP)
	$(BIN)/python -m dffsm.studies.adaptation sims/paper_tuned.toml --out out/adaptation

# The README's robustness table (200 plants each; one worker: ~20-30 min apiece on 2 cores).
sweep-tuned: $(STAMP)
	$(BIN)/dffsm sweep sims/sweep_paper_tuned.toml --out out/sweep-tuned --quiet
	$(BIN)/dffsm sweep sims/sweep_paper.toml --out out/sweep-paper --quiet
