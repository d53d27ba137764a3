"""Start-up of the commands where users wait (issue 15, item 2), each in a fresh interpreter.

- ``pidkit --help`` (no command module, no numerical library imported);
- ``pidkit qrawcp --num 1 --den "1 2 1" --kd 10 --json`` with its generated code cached (numpy,
  scipy.linalg and the generated module; no SymPy);
- ``pidkit routh "s^3+2*s^2+3*s+1" --param K`` (SymPy: the Routh array is symbolic);
- ``pidkit build`` warm, nothing changed, on a copy of ``build/cache`` (the report is left as it
  is: registry and report manifests, no study module imported).  The first build of the copy
  recomputes what the sources changed since that cache was made (it is not timed); skipped when
  there is no ``build/cache``.  ``PIDKIT_BENCH_BUILD=DIR`` times a warmed build folder of yours
  instead (it is built into, so not the lead's ``build/``).

Targets (a quiet 2-core machine): ``--help`` <= 0.2 s, qrawcp <= 0.3 s, warm build <= 1 s.

    .venv/bin/python -m pytest benchmarks/bench_startup.py --benchmark-only -p no:cacheprovider
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def _pidkit(*args: str, env: dict | None = None) -> None:
    r = subprocess.run([sys.executable, "-m", "reports", *args], cwd=REPO, capture_output=True,
                       env={**os.environ, "OPENBLAS_NUM_THREADS": "1", **(env or {})},
                       timeout=3600)
    assert r.returncode in (0, 1), r.stderr  # 1: a crashed study (the report is still written)


def test_help(benchmark):
    benchmark.pedantic(_pidkit, args=("--help",), rounds=10, iterations=1)


def test_qrawcp_cached(benchmark, tmp_path):
    env = {"PIDKIT_GEN_DIR": str(tmp_path / "gen")}
    args = ("qrawcp", "--num", "1", "--den", "1 2 1", "--kd", "10", "--json")
    _pidkit(*args, env=env)  # derive and generate once
    benchmark.pedantic(_pidkit, args=args, kwargs={"env": env}, rounds=10, iterations=1)


def test_routh(benchmark):
    benchmark.pedantic(_pidkit, args=("routh", "s^3+2*s^2+3*s+1", "--param", "K"), rounds=5,
                       iterations=1)


@pytest.fixture(scope="module")
def warm_build(tmp_path_factory) -> Path:
    mine = os.environ.get("PIDKIT_BENCH_BUILD")
    if mine:
        folder = Path(mine)
    else:
        cache = REPO / "build" / "cache"
        if not cache.is_dir():
            pytest.skip("no build/cache to start from (run make report first)")
        folder = tmp_path_factory.mktemp("warm-build")
        shutil.copytree(cache, folder / "cache")
    _pidkit("build", "--out", str(folder))  # whatever the sources changed: recomputed here
    _pidkit("build", "--out", str(folder))  # the manifests are written: now nothing changes
    return folder


def test_build_warm_unchanged(benchmark, warm_build):
    benchmark.pedantic(_pidkit, args=("build", "--out", str(warm_build)), rounds=10,
                       iterations=1)
