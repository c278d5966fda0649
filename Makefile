# Two entry points for a fresh machine with Python 3.11 and make:
#   make reproduce   build .venv from environment.lock (if missing), then run the pipeline
#   make test        build .venv from environment.lock (if missing), then run the tests
PYTHON ?= python3.11
VENV := .venv
PY := $(VENV)/bin/python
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

.PHONY: reproduce test venv bench clean-venv

$(VENV)/.installed: environment.lock pyproject.toml
	@command -v $(PYTHON) >/dev/null 2>&1 || { echo "$(PYTHON) not found: install Python 3.11 or run make PYTHON=/path/to/python3.11"; exit 1; }
	rm -rf $(VENV)
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --no-deps --require-hashes -r environment.lock
	$(PY) -m pip install --quiet --no-deps --no-build-isolation -e .
	$(PY) -m compileall -q $(VENV)/lib >/dev/null 2>&1 || true
	touch $@

venv: $(VENV)/.installed

reproduce: venv
	PATH="$(CURDIR)/$(VENV)/bin:$$PATH" dvc repro

test: venv
	$(PY) -m pytest

bench: venv
	$(PY) -m benchmarks.bench

clean-venv:
	rm -rf $(VENV)
