# Quickstart: `make demo` and `make test` on a machine that has only python3.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

DOCS_STAMP := $(VENV)/.installed-docs

.PHONY: demo test test-rotor lint docs bench bench-all clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test,dev]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/asymdesign demo

# one pytest-xdist worker per core; conftest.py pins BLAS to one thread per worker
test: $(STAMP)
	$(BIN)/python -m pytest -q -n auto

# the ROSS cross-checks of tests/test_rotor.py (skipped by `make test` without ROSS): the rotor
# extra is about 1 GB installed (ROSS pulls numba, pandas, pyarrow, CoolProp, ...)
test-rotor: $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[rotor]'
	$(BIN)/python -m pytest -q tests/test_rotor.py

# the site (docs/): warnings are errors; the examples of the gallery run on the first build
# and are cached in docs/_build/gallery-cache (rerun when an example file changes)
$(DOCS_STAMP): $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[docs]'
	touch $(DOCS_STAMP)

docs: $(DOCS_STAMP)
	$(BIN)/sphinx-build -W --keep-going -j 2 -b html docs docs/_build/html

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks

bench: $(STAMP)
	$(BIN)/python -m benchmarks

bench-all: bench
	$(BIN)/python benchmarks/bench_symbolic.py
	$(BIN)/python benchmarks/bench_design.py
	$(BIN)/python benchmarks/bench_grasp.py

clean:
	rm -rf $(VENV) build src/*.egg-info .pytest_cache .hypothesis bench_results docs/_build \
		docs/api/reference docs/api/generated
