"""Benchmarks of ``pidkit plant analyse`` (run: ``make bench`` or
``pytest benchmarks/bench_plant.py --benchmark-only -o python_files='bench_*.py'``).

The plant: an order-4 plant with one uncertain parameter (the Manutec robot axis of Chapter 3's
Example 4 with its slowest pole uncertain), ``10/(s (s + a)(s + 40)(s + 45))``,
``a in [1.5, 2.5]``, ``bounds = ["a"]``.  Target (issue 12): under 5 s cold, under 1 s warm.

- ``cli_cold``: ``pidkit plant analyse FILE --json`` in a fresh process with empty
  generated-code and result caches (imports, SymPy derivations, code generation, numerics);
- ``cli_warm``: the same command again (the result cache answers);
- ``analyse_in_process``: :func:`numeric.plant_analysis.analyse` in this process (imports done,
  generated code on disk), the computation alone.
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PLANT = """\
name = "Manutec axis, slow pole uncertain"
[plant]
num = "10"
den = "s*(s + a)*(s + 40)*(s + 45)"
[parameters]
a = { nominal = 2.0, interval = [1.5, 2.5] }
[analysis]
bounds = ["a"]
"""


@pytest.fixture
def plant_file(tmp_path):
    f = tmp_path / "order4.toml"
    f.write_text(PLANT, encoding="utf-8")
    return f


def _cli(f: Path, env: dict) -> None:
    p = subprocess.run([sys.executable, "-m", "reports", "plant", "analyse", str(f), "--json"],
                       capture_output=True, text=True, env=env, cwd=REPO)
    assert p.returncode == 0, p.stderr


def test_cli_cold(benchmark, plant_file, tmp_path):
    counter = iter(range(10**6))
    env_holder = {}

    def setup():
        k = next(counter)
        env_holder["env"] = dict(os.environ, PIDKIT_GEN_DIR=str(tmp_path / f"gen{k}"),
                                 PIDKIT_CACHE_DIR=str(tmp_path / f"cache{k}"))
        return (plant_file, env_holder["env"]), {}

    benchmark.pedantic(_cli, setup=setup, rounds=3, iterations=1)


def test_cli_warm(benchmark, plant_file, tmp_path):
    env = dict(os.environ, PIDKIT_GEN_DIR=str(tmp_path / "gen"),
               PIDKIT_CACHE_DIR=str(tmp_path / "cache"))
    _cli(plant_file, env)
    benchmark.pedantic(_cli, args=(plant_file, env), rounds=5, iterations=1)


def test_analyse_in_process(benchmark, plant_file, tmp_path, monkeypatch):
    from numeric.plant import load
    from numeric.plant_analysis import analyse

    monkeypatch.setenv("PIDKIT_GEN_DIR", str(tmp_path / "gen"))
    pf = load(plant_file)
    analyse(pf)
    result = benchmark.pedantic(analyse, args=(pf,), rounds=3, iterations=1)
    assert result.cross_checks_agree
