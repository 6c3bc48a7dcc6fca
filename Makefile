# Quickstart: `make demo` and `make test` on a machine that has only python3.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

DOCS_STAMP := $(VENV)/.installed-docs

.PHONY: demo test test-rotor lint docs bench bench-all clean FORCE

# The venv belongs to one interpreter: `make test PYTHON=python3.12` in a clone whose .venv was
# made by another one rebuilds the venv. A venv's python reports its base interpreter's
# sys.version (version, build, compiler), so the two are compared on every run; the stamp
# records the interpreter it was installed with.
PYTHON_VERSION := $(shell $(PYTHON) -c 'import sys; print(sys.version)' 2>/dev/null)
VENV_VERSION   := $(shell $(BIN)/python -c 'import sys; print(sys.version)' 2>/dev/null)
ifneq ($(PYTHON_VERSION),$(VENV_VERSION))
$(STAMP): FORCE
endif

$(STAMP): pyproject.toml
	@test -n "$(PYTHON_VERSION)" || { echo "make: $(PYTHON) does not run (set PYTHON=...)" >&2; exit 1; }
	@if [ "$(VENV_VERSION)" != "$(PYTHON_VERSION)" ] && [ -d $(VENV) ]; then \
	    echo "$(VENV) was made by Python $(or $(VENV_VERSION),?), PYTHON=$(PYTHON) is $(PYTHON_VERSION): rebuilding it"; \
	    rm -rf $(VENV); \
	fi
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test,dev]'
	$(BIN)/python -c 'import sys; print(sys.executable, sys.version)' > $(STAMP)

demo: $(STAMP)
	$(BIN)/asymdesign demo

# one pytest-xdist worker per core; conftest.py pins BLAS to one thread per worker
test: $(STAMP)
	$(BIN)/python -m pytest -q -n auto --dist loadgroup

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
	$(BIN)/ruff check src tests benchmarks conftest.py

bench: $(STAMP)
	$(BIN)/python -m benchmarks

bench-all: bench
	$(BIN)/python benchmarks/bench_symbolic.py
	$(BIN)/python benchmarks/bench_design.py
	$(BIN)/python benchmarks/bench_grasp.py

clean:
	rm -rf $(VENV) build src/*.egg-info .pytest_cache .hypothesis bench_results docs/_build \
		docs/api/reference docs/api/generated
