# Quick start: `make demo` (the paper scenario) and `make test`.
# Both create .venv with python3 and install dffsm in it on first use.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test lint bench figures clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/dffsm run sims/paper.toml --out out/paper

test: $(STAMP)
	$(BIN)/python -m pytest

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/mypy

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_model.py
	$(BIN)/dffsm bench --json out/bench.json --plugin examples/task_pd_compiled.toml

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache

# The README's figures and comparison tables (60 s runs under three controllers), and the
# momentum study (error against L_z, four controllers).
figures: $(STAMP)
	$(BIN)/dffsm compare sims/paper.toml --controllers adsc-smdo,adsc,ct-pd --out out/compare-paper --quiet
	$(BIN)/dffsm compare sims/paper_tuned.toml --controllers adsc-smdo,adsc,ct-pd --out out/compare-tuned --quiet
	$(BIN)/dffsm sweep sims/sweep_momentum.toml --out out/sweep-momentum --quiet
