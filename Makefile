# Every target makes its own virtual environment, so a fresh clone needs only Python >= 3.11.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP_RUN := $(VENV)/.installed-run
STAMP_DEV := $(VENV)/.installed-dev
STAMP_DOCS := $(VENV)/.installed-docs

.PHONY: demo test test-all test-numba-floor test-baselines bench docs docs-check clean

# The venv's own pip, not upgraded: Python 3.11 ships pip 22.3 or newer, and editable installs
# from pyproject.toml need 21.3; the upgrade cost a fresh clone about 3 s before anything ran.
$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

$(STAMP_RUN): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[fast]'
	touch $@

# The tests run the fast engine: its kernels compile here, side by side in processes of their own
# (rvq.runs.warmup), instead of one after another inside the test run.
$(STAMP_DEV): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	$(BIN)/rvq compile
	touch $@

$(STAMP_DOCS): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[docs]'
	touch $@

demo: $(STAMP_RUN)
	$(BIN)/rvq reproduce --quick --out results/demo

# The default run compares the engines on short runs; then one full-length default run of each
# paper task, the cheapest case of its full_equivalence tier (tests/compiled), each named in the log
# with its outcome (-rA). A case renamed here and not there is an error, not a silent skip.
FULL_EQUIVALENCE_CASES := \
	'tests/compiled/test_fast_equivalence.py::test_fast_engine_matches_long_runs_on_many_seeds[q4]' \
	'tests/compiled/test_bar_equivalence.py::test_fast_engine_matches_the_paper_task_on_several_seeds[rvq]'

# The default run spreads its test files over one process per core (pytest-xdist): a file's tests stay in
# one process, so a fixture that trains runs (the quick suite, the quick reproduce) is built once.
PARALLEL := -n auto --dist loadfile

test: $(STAMP_DEV)
	$(BIN)/python -m pytest $(PARALLEL)
	$(BIN)/python -m pytest -m full_equivalence -rA $(FULL_EQUIVALENCE_CASES)

# Every tier but baselines: the full_equivalence cases and the slow statistical checks too (pyproject.toml).
test-all: $(STAMP_DEV)
	$(BIN)/python -m pytest $(PARALLEL) -m 'not baselines'

# The engine-equivalence tests on the oldest numba that pyproject.toml allows, in a venv of its own
# (numpy as pip picks it for that numba). Its kernels compile ahead, as for make test; each numba
# release caches in a directory of its own (rvq.compiled.cache), so the two venvs do not evict each other.
NUMBA_FLOOR ?= 0.67.*
FLOOR_VENV := .venv-numba067
FLOOR_STAMP := $(FLOOR_VENV)/.installed
ENGINE_EQUIVALENCE := tests/compiled tests/agents/test_compiled_agent.py tests/agents/test_product_commands.py \
	tests/units/test_learner_steps.py tests/units/test_traces.py tests/test_same_bits.py tests/test_golden.py

$(FLOOR_STAMP): pyproject.toml
	$(PYTHON) -m venv $(FLOOR_VENV)
	$(FLOOR_VENV)/bin/python -m pip install --quiet -e '.[fast]' 'numba==$(NUMBA_FLOOR)' 'pytest>=8' 'hypothesis>=6.100'
	$(FLOOR_VENV)/bin/rvq compile
	touch $@

test-numba-floor: $(FLOOR_STAMP)
	$(FLOOR_VENV)/bin/python -c "import numba, numpy; print('numba', numba.__version__, 'numpy', numpy.__version__)"
	$(FLOOR_VENV)/bin/python -m pytest $(ENGINE_EQUIVALENCE)

# A CPU torch before the extra: PyPI's torch for Linux is the multi-GB CUDA build (docs/baselines.md).
# The +cpu local version pins the CPU build: PyPI has no such file, so neither install below can fall
# back to CUDA. The first finds it where pip's own configuration keeps wheels (find-links, as on the
# project's machines), without asking any other index; the second asks PyTorch's CPU index.
TORCH_CPU ?= torch==2.13.0+cpu
TORCH_INDEX ?= https://download.pytorch.org/whl/cpu

test-baselines: $(STAMP_DEV)
	$(BIN)/python -m pip install --quiet '$(TORCH_CPU)' 2>/dev/null || \
		$(BIN)/python -m pip install --quiet '$(TORCH_CPU)' --extra-index-url $(TORCH_INDEX)
	$(BIN)/python -m pip install --quiet -e '.[baselines]'
	$(BIN)/python -m pytest -m baselines

# The guide as a site in build/site (mkdocs.yml): strict, so a warning (a broken link or anchor, a
# page left out of the nav, a docstring the API pages cannot read) fails the build.
docs: $(STAMP_DOCS)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict

# The built site in headless Chromium (Debian's chromium; the test skips without it).
docs-check: docs $(STAMP_DEV)
	$(BIN)/python -m pytest -rA tests/docs/test_docs_site.py

bench: $(STAMP_RUN)
	$(BIN)/rvq bench

clean:
	rm -rf $(VENV) $(FLOOR_VENV) results build src/*.egg-info
