# Two set-up commands on a fresh machine: `make report` and `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# The batched simulations and the Riccati solves use small matrices, for which BLAS threads only
# cost time (scipy.linalg.expm/solve_continuous_are ~100x slower with threads on 2 busy cores).
export OPENBLAS_NUM_THREADS ?= 1
export OMP_NUM_THREADS ?= 1

.PHONY: report test test-fast lint bench clean gui lock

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

# The one source of dependencies is pyproject.toml ([project] dependencies and the `test`
# extra); requirements.lock pins them (and setuptools, the build dependency) for `make report`.
# pip-compile keeps the existing pins it can; it runs from its own throw-away venv so .venv
# stays exactly the lock.
lock:
	$(PY) -m venv build/.lock-tools
	build/.lock-tools/bin/python -m pip install --quiet pip-tools
	build/.lock-tools/bin/pip-compile --quiet --extra test --all-build-deps --strip-extras \
		--allow-unsafe --no-emit-index-url --no-emit-find-links \
		--output-file requirements.lock pyproject.toml
	rm -rf build/.lock-tools

clean:
	rm -rf build/report build/gen build/cache build/.report-*
