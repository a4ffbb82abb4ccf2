# Every target makes its own virtual environment, so a fresh clone needs only Python >= 3.11.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP_RUN := $(VENV)/.installed-run
STAMP_DEV := $(VENV)/.installed-dev

.PHONY: demo test test-all test-baselines bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP_RUN): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[fast]'
	touch $@

$(STAMP_DEV): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $@

demo: $(STAMP_RUN)
	$(BIN)/rvq reproduce --quick --out results/demo

test: $(STAMP_DEV)
	$(BIN)/python -m pytest

test-all: $(STAMP_DEV)
	$(BIN)/python -m pytest -m 'not baselines'

test-baselines: $(STAMP_DEV)
	# a CPU torch first: a plain install would pull the multi-GB CUDA build (docs/baselines.md)
	$(BIN)/python -m pip install --quiet 'torch==2.13.0' || \
		$(BIN)/python -m pip install --quiet torch --index-url https://download.pytorch.org/whl/cpu
	$(BIN)/python -m pip install --quiet -e '.[baselines]'
	$(BIN)/python -m pytest -m baselines

bench: $(STAMP_RUN)
	$(BIN)/python benchmarks/throughput.py

clean:
	rm -rf $(VENV) results build src/*.egg-info
