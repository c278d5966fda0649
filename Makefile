# Two entry points for a fresh machine with Python 3.11 and make:
#   make reproduce   build .venv from environment.lock (if missing), then run the pipeline
#   make test        build .venv from environment.lock (if missing), then run the whole test suite
# for working on the code:
#   make test-fast   the tests not marked slow or pipeline (about a minute)
#   make lint        ruff (pyflakes, pycodestyle, isort) over the code, the tests and the notebooks
# and one for changing a figure by hand:
#   make lab         JupyterLab from .venv on the repository, with the notebooks' kernel (irs-lib)
PYTHON ?= python3.11
VENV := .venv
PY := $(VENV)/bin/python
# the Jupyter kernel the notebooks name (their metadata) and papermill runs (dvc.yaml): .venv's python,
# registered inside .venv so that nothing outside the repository is touched
KERNEL := irs-lib
KERNEL_INSTALL = $(PY) -m ipykernel install --sys-prefix --name $(KERNEL) --display-name "irs_lib (.venv)"
export DVC_NO_ANALYTICS := 1
export MPLBACKEND := Agg
export MPLCONFIGDIR := $(CURDIR)/.cache/matplotlib
export XDG_CACHE_HOME := $(CURDIR)/.cache
export XDG_CONFIG_HOME := $(CURDIR)/.cache/config
export XDG_DATA_HOME := $(CURDIR)/.cache/data
export RERUN_ANALYTICS := 0
# one BLAS thread per process: oversubscribed OpenBLAS threads ran small products 40x slower here,
# and parallelism comes from the sweep's worker processes
export OPENBLAS_NUM_THREADS := 1
export OMP_NUM_THREADS := 1
export MKL_NUM_THREADS := 1

.PHONY: reproduce test test-fast lint venv kernel lab bench clean-venv
# pytest-xdist workers (auto: one per core); --dist loadscope keeps a module's tests, and so its
# module-scoped fixtures (the pipeline run), on one worker; --no-loadscope-reorder hands the modules out
# in the order tests/conftest.py sorts them (the longest first) instead of by their number of tests
PYTEST_WORKERS ?= auto
PYTEST_PARALLEL = -n $(PYTEST_WORKERS) --dist loadscope --no-loadscope-reorder

# pip unpacks without compiling, then compileall compiles the bytecode on every core (imports then need no
# recompiling under PYTHONDONTWRITEBYTECODE): 59 s against 77 s for pip compiling as it installs, measured here
$(VENV)/.installed: environment.lock pyproject.toml
	@command -v $(PYTHON) >/dev/null 2>&1 || { echo "$(PYTHON) not found: install Python 3.11 or run make PYTHON=/path/to/python3.11"; exit 1; }
	rm -rf $(VENV)
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --no-compile --no-deps --require-hashes -r environment.lock
	$(PY) -m pip install --quiet --no-deps --no-build-isolation -e .
	$(KERNEL_INSTALL)
	$(PY) -m compileall -q -j 0 $(VENV)/lib >/dev/null 2>&1 || true
	touch $@

venv: $(VENV)/.installed

# (re-)register the kernel in an existing .venv; a fresh .venv has it already
kernel: venv
	$(KERNEL_INSTALL)

# Jupyter refuses to run as root unless told (containers often are root); LAB_ARGS adds options, e.g. --no-browser
LAB_ARGS ?=
lab: kernel
	$(VENV)/bin/jupyter lab --notebook-dir=. $(if $(filter 0,$(shell id -u)),--allow-root) $(LAB_ARGS)

reproduce: venv
	PATH="$(CURDIR)/$(VENV)/bin:$$PATH" dvc repro

test: venv
	$(PY) -m pytest $(PYTEST_PARALLEL)

test-fast: venv
	$(PY) -m pytest $(PYTEST_PARALLEL) -m "not slow and not pipeline"

lint: venv
	$(VENV)/bin/ruff check .

bench: venv
	$(PY) -m benchmarks.bench

clean-venv:
	rm -rf $(VENV)
