# Two set-up commands on a fresh machine: `make report` and `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# The batched simulations and the Riccati solves use small matrices, for which BLAS threads only
# cost time (scipy.linalg.expm/solve_continuous_are ~100x slower with threads on 2 busy cores).
export OPENBLAS_NUM_THREADS ?= 1
export OMP_NUM_THREADS ?= 1

.PHONY: report test test-fast lint bench clean gui

$(STAMP): requirements.lock pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet -r requirements.lock
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e .
	touch $(STAMP)

report: $(STAMP)
	$(BIN)/pidkit build

# The whole suite on all cores (pytest-xdist; `--dist loadgroup` from pyproject.toml keeps the
# tests that share an expensive fixture on one worker). What CI runs (.ci/run).
test: lint
	$(BIN)/python -m pytest -n auto

# The edit loop: no tests marked `slow` (the report builds, the browser GUI, the long study
# ensembles) and 20 hypothesis examples per property instead of 100. `make test` keeps everything.
test-fast: $(STAMP)
	$(BIN)/python -m pytest -n auto -m "not slow" --hypothesis-profile=pidkit-fast

lint: $(STAMP)
	$(BIN)/python -m ruff check derive numeric reports tests benchmarks gui

bench: $(STAMP)
	$(BIN)/python -m pytest benchmarks -o python_files='bench_*.py' -o addopts=-q -p no:xdist \
		--benchmark-only \
		--benchmark-columns=min,median,max,rounds -p no:cacheprovider

# The interactive GUI of thesis Section 5.6 on http://127.0.0.1:5006/ (PORT=... to change).
gui: $(STAMP)
	$(BIN)/pidkit gui --port $(or $(PORT),5006)

clean:
	rm -rf build/report build/gen build/cache build/.report-*
