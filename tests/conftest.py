"""Test-suite configuration.

Hypothesis: no per-example deadline anywhere (CI runs on two shared cores) and, under CI
(``CI`` set, as ``.ci/run`` is run), a derandomised profile so a submission's result does not
depend on the random draw; locally the default random profile keeps exploring new examples.
A property that fails is reported with its seed (``--hypothesis-seed``) either way.
``--hypothesis-profile=pidkit-fast`` (``make test-fast``) draws 20 examples per property
instead of 100: for the edit loop only; ``make test`` keeps the full profile.

Parallel runs (pytest-xdist, ``make test`` runs ``-n auto --dist loadgroup``): nothing a test
writes is shared between workers.

- Each process (every xdist worker, or the one process of a serial run) gets its own folder
  for the generated code (``$PIDKIT_GEN_DIR``), the command caches (``$PIDKIT_CACHE_DIR``) and
  the default build folder (``$PIDKIT_BUILD_DIR``), set before collection and removed at the
  end; tests that need another folder still set their own (``tmp_path`` is per worker too).
  Subprocesses started by tests (the CLI, the GUI server) inherit them.
- The hypothesis example database: each worker writes its own
  ``.hypothesis/examples-<worker>`` and reads, read-only, the others (and the serial run's
  ``.hypothesis/examples``), so a failing example found on one worker is replayed on whichever
  worker runs that test next time.  (Derandomised CI runs use no database.)
- Tests that share an expensive fixture go to one worker (``--dist loadgroup`` sends each
  ``xdist_group`` to one worker), so the fixture is computed once
  (:func:`pytest_collection_modifyitems`), first that applies: the test's own
  ``@pytest.mark.xdist_group`` (``tests/test_report.py`` names one group per build, so its four
  builds spread over the workers); ``browser`` for every test of a module that drives Chromium (the
  GUI, the ledger page: one Chromium at a time on two cores, not one per worker); else
  ``module:<file>`` for a test that uses a module- or class-scoped fixture of its own module
  (a study run is not repeated on every worker).  The rest are spread one by one.
- ``slow`` (left out by ``make test-fast``): the tests of :data:`SLOW` and those marked in
  their files.
- Nothing races: a module fixture that builds a report or runs a study writes only into its
  worker's ``tmp_path_factory`` folder (per worker under xdist), and the groups above make
  each such fixture run on one worker only.  The one thing shared between workers is
  :func:`thesis_cache`, the cache of one cold build of the whole report, written once under a
  file lock and then only read (each building fixture works on its own copy:
  :func:`seeded_build`).
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

from hypothesis import settings

settings.register_profile("pidkit", deadline=None)
settings.register_profile("pidkit-ci", deadline=None, derandomize=True, print_blob=True)
settings.register_profile("pidkit-fast", deadline=None, max_examples=20)

#: the folders each test process gets for itself (see the module docstring)
PER_WORKER_ENV = {"PIDKIT_GEN_DIR": "gen", "PIDKIT_CACHE_DIR": "cache",
                  "PIDKIT_BUILD_DIR": "build"}


def worker_id() -> str:
    """``gw0``, ``gw1``, ... under pytest-xdist; ``main`` in a serial run."""
    return os.environ.get("PYTEST_XDIST_WORKER", "main")


def _example_database():
    """The worker's own directory database, plus the other workers' read-only."""
    from hypothesis.configuration import storage_directory
    from hypothesis.database import (
        DirectoryBasedExampleDatabase,
        MultiplexedDatabase,
        ReadOnlyDatabase,
    )

    shared = storage_directory("examples", intent_to_write=False).path
    worker = os.environ.get("PYTEST_XDIST_WORKER")
    if worker is None:
        return DirectoryBasedExampleDatabase(shared)
    own = shared.with_name(f"examples-{worker}")
    others = [p for p in sorted(shared.parent.glob("examples*")) if p.is_dir() and p != own]
    return MultiplexedDatabase(
        DirectoryBasedExampleDatabase(own),
        *(ReadOnlyDatabase(DirectoryBasedExampleDatabase(p)) for p in others))


if os.environ.get("PYTEST_XDIST_WORKER") and not os.environ.get("CI"):
    settings.register_profile("pidkit", deadline=None, database=_example_database())
    settings.register_profile("pidkit-fast", deadline=None, max_examples=20,
                              database=_example_database())
settings.load_profile("pidkit-ci" if os.environ.get("CI") else "pidkit")

_SAVED_ENV: dict[str, str | None] = {}
_WORKER_DIR: list[Path] = []


def pytest_configure(config):
    """Give this process its own generated-code, cache and build folders (before collection)."""
    if _WORKER_DIR:
        return
    root = Path(tempfile.mkdtemp(prefix=f"pidkit-tests-{worker_id()}-"))
    _WORKER_DIR.append(root)
    for var, sub in PER_WORKER_ENV.items():
        _SAVED_ENV[var] = os.environ.get(var)
        os.environ[var] = str(root / sub)


def pytest_unconfigure(config):
    for var, old in _SAVED_ENV.items():
        if old is None:
            os.environ.pop(var, None)
        else:
            os.environ[var] = old
    _SAVED_ENV.clear()
    while _WORKER_DIR:
        shutil.rmtree(_WORKER_DIR.pop(), ignore_errors=True)


#: left out by ``make test-fast`` (``-m "not slow"``): each took >= 10 s, or its module's
#: fixtures did (a study run), in a serial run on two busy cores (2026-12-21, load 6-15).
#: A prefix of node ids: a module, a test, or one parametrised case.  ``make test`` runs them.
SLOW = (
    "tests/test_adaptive.py::test_modified_policy_bounded_on_noise_seeds",
    "tests/test_adaptive.py::test_cips_alpha_zero_is_the_two_loop_pid",
    "tests/test_adaptive_law.py::test_reduction_general_orders_1_to_5",
    "tests/test_adaptive_law.py::test_denominator_is_b0_di_along_simulated_trajectory",
    "tests/test_build_output.py::test_generated_code_and_cache_go_under_the_build_folder[2-spawn]",
    "tests/test_ch2_study.py::",
    "tests/test_ch3_examples.py::",
    "tests/test_ch3_rips.py::",
    "tests/test_ch4_study.py::",
    "tests/test_ch5_mass.py::test_claims_file_covers_the_studies",
    "tests/test_ch5_modified.py::",
    "tests/test_ch5_robust.py::",
    "tests/test_ch6_a.py::",
    "tests/test_cips_sim.py::test_batch_equals_individual_runs",
    "tests/test_cips_sim.py::test_energy_is_conserved_without_friction_and_force",
    "tests/test_cips_sim.py::test_nonlinear_small_angle_equals_linearised",
    "tests/test_cips_sim.py::test_nonlinear_delay_buffer_matches_linearised_small_angle",
    "tests/test_cli_plant.py::test_analyse_dc_motor_json_and_cache",
    "tests/test_cli_plant.py::test_subprocess",
    "tests/test_figure_layout.py::test_legends_clear_for_random_traces",
    "tests/test_figure_layout.py::test_layout_is_byte_stable",
    "tests/test_gui_model.py::test_rips_pid_pair_converges_to_numeric_rips_at_rate_dt",
    "tests/test_nonlinear.py::test_grc_literal_limiter_diverges_and_the_chosen_scheme_stays",
    "tests/test_plant_analysis.py::",
    "tests/test_plant_objects.py::test_random_stable_plants_agree_across_forms",
    "tests/test_plant_report.py::",
    "tests/test_qrawcp.py::test_matching_with_zeros_solves_the_full_loop_polynomial",
    "tests/test_qrawcp_auto.py::test_auto_finds_a_stabilising_pole_whenever_the_grid_has_one",
    "tests/test_routh_axis.py::test_root_counts_match_construction",
    "tests/test_routh_axis.py::test_29_symbol_quartic_builds_and_matches_the_standard_array",
    "tests/test_sbl_common.py::test_common_region_agrees_with_root_counting",
    "tests/test_simulate.py::test_fast_switching_through_the_band_is_located",
    "tests/test_tutorial.py::",
)

#: a module with a fixture of this name drives Chromium: all its tests go to the one group
#: ``browser`` (one worker, one Chromium at a time)
BROWSER_FIXTURES = {"browser", "chromium_path"}

#: Debian's Chromium (Playwright cannot download its own browsers here; .ci/run installs it)
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def _fixture(*args, **kwargs):
    import pytest

    return pytest.fixture(*args, **kwargs)


@_fixture(scope="module")
def chromium_path() -> str:
    """The Chromium executable; the test is skipped without one, except under CI (``$CI``),
    where a missing Chromium is an error (.ci/run must install it)."""
    import pytest

    if CHROMIUM is None:
        if os.environ.get("CI"):  # pragma: no cover - CI must have it
            raise RuntimeError("chromium is missing under CI: .ci/run must install it")
        pytest.skip("chromium is not installed (apt-get install chromium; .ci/run does it)")
    return CHROMIUM


@_fixture(scope="module")
def browser(chromium_path):
    """One headless Chromium per test module, driven by Playwright for Python."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=chromium_path, args=["--no-sandbox"])
        yield b
        b.close()


def _own_module_fixture(item, module: str) -> bool:
    info = getattr(item, "_fixtureinfo", None)
    for name in info.names_closure if info is not None else ():
        defs = info.name2fixturedefs.get(name) or ()
        if defs and defs[-1].scope in ("module", "class") and defs[-1].baseid == module:
            return True
    return False


def pytest_collection_modifyitems(config, items):
    """The ``slow`` marks of :data:`SLOW` and the xdist groups (see the module docstring)."""
    import pytest

    def module_of(item):
        return item.nodeid.split("::", 1)[0]

    browsers = {module_of(item) for item in items
                if BROWSER_FIXTURES & set(getattr(item, "fixturenames", ()))}
    for item in items:
        module = module_of(item)
        if item.nodeid.startswith(SLOW):
            item.add_marker(pytest.mark.slow)
        if item.get_closest_marker("xdist_group") is not None:
            continue
        if module in browsers:
            item.add_marker(pytest.mark.xdist_group("browser"))
        elif _own_module_fixture(item, module):
            item.add_marker(pytest.mark.xdist_group(f"module:{module}"))


def _project_dirs(folder: Path, claims: dict[str, str]) -> tuple[Path, Path]:
    """``(claims folder, source root)`` of a fake project under ``folder``: the claims files
    ``{name: text}`` and a one-file ``derive/`` (the sources a build fingerprints)."""
    claims_dir = folder / "claims"
    claims_dir.mkdir()
    for name, text in claims.items():
        (claims_dir / name).write_text(text, encoding="utf-8")
    root = folder / "src"
    (root / "derive").mkdir(parents=True)
    (root / "derive" / "a.py").write_text("x = 1\n", encoding="utf-8")
    return claims_dir, root


def shared_tmp(tmp_path_factory) -> Path:
    """A folder shared by every worker of this test run (the parent of the workers' base
    folders under pytest-xdist; the base folder of a serial run)."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


@_fixture(scope="session")
def thesis_cache(tmp_path_factory) -> Path:
    """The study and figure cache of ONE cold build of the whole thesis report per test run.

    Made by the first worker that needs it (``pipeline.build(jobs=None)``: both cores), under an
    exclusive lock on a file in :func:`shared_tmp`; the other workers wait for it and reuse it.
    The tests that build chapters of the real report (:func:`seeded_build`) start from a copy,
    so each study is computed once per run instead of once per building fixture.  What they
    assert is unchanged: the cache is keyed by content (sources, settings, library versions), a
    warm build writes the same bytes as a cold one
    (``tests/test_report.py::test_cached_and_uncached_builds_are_byte_identical`` keeps the
    uncached path), and the cold build's own result is checked here (no study crashed)."""
    import fcntl

    from reports import pipeline

    shared = shared_tmp(tmp_path_factory)
    folder = shared / "thesis-build"
    with open(shared / "thesis-build.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file is closed
        done = folder / "complete"
        if not done.exists():
            shutil.rmtree(folder, ignore_errors=True)
            result = pipeline.build(out=folder, jobs=None, use_cache=False)
            assert result.crashed == [], result.crashed
            done.write_text("the cold build of every chapter finished\n", encoding="utf-8")
    return folder / "cache"


def seed_cache(cache: Path, out: Path) -> Path:
    """Give the build folder ``out`` its own copy of :func:`thesis_cache` (hard links: the
    cache replaces entries atomically, never writes into one) and return ``out``."""
    target = out / "cache"
    target.mkdir(parents=True, exist_ok=True)
    for entry in cache.iterdir():
        if entry.is_file():
            try:
                os.link(entry, target / entry.name)
            except OSError:
                shutil.copy2(entry, target / entry.name)
    return out


@_fixture(scope="session")
def seed_thesis_cache(thesis_cache):
    """``seed_thesis_cache(out) -> out``: :func:`seed_cache` from :func:`thesis_cache` (for a
    test that builds through the command line)."""
    return lambda out: seed_cache(thesis_cache, Path(out))


@_fixture(scope="session")
def seeded_build(thesis_cache):
    """``seeded_build(out, **kw)``: :func:`reports.pipeline.build` of the real report into
    ``out``, its cache seeded from :func:`thesis_cache` (the studies and figures are not
    recomputed; the pages, tables and ledger are written as by any build)."""
    from reports import pipeline

    def build(out: Path, **kw):
        return pipeline.build(out=seed_cache(thesis_cache, Path(out)), **kw)

    return build


@_fixture(scope="session")
def project_dirs():
    """:func:`_project_dirs`: the claims and source folders of the pipeline tests' fake
    projects."""
    return _project_dirs
