"""First paint of the report's pages in headless Chromium from ``file://`` (pytest-benchmark
with Playwright; no timed assertions).

Every HTML page of the report (:data:`PAGES`: index, ledger, errata, provenance and each
chapter).  Each round opens the page in a fresh browser context and records, from the page's own
Performance API, the first contentful paint and, for the ledger, ``ledger-ready`` (the mark
``static/ledger.js`` sets when Tabulator has drawn the first rows); their medians are in the
benchmark's ``extra_info`` (ms).  The benchmark's own time is the whole load as Playwright sees
it (navigation to ready).

The report: ``PIDKIT_BENCH_REPORT=<report folder>`` (e.g. a full report built warm with
``pidkit build --out /tmp/x``, then ``/tmp/x/report``), else Chapter 2 built into a temporary
folder (about 5 s).  Skips without Chromium.

    .venv/bin/python -m pytest benchmarks/bench_report_pages.py -o python_files='bench_*.py' \\
        -o addopts="" --benchmark-only

(``-o addopts=""``: the project's ``--dist loadgroup`` makes pytest-benchmark disable itself.)
"""

from __future__ import annotations

import os
import shutil
import statistics
from pathlib import Path

import pytest

from reports import pipeline

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
#: every page a full report has (those a partial build lacks are skipped)
PAGES = ["ledger.html", "index.html", "errata.html", "provenance.html",
         *(f"ch{n}.html" for n in range(2, 7))]
ROUNDS = 5


@pytest.fixture(scope="module")
def report(tmp_path_factory) -> Path:
    given = os.environ.get("PIDKIT_BENCH_REPORT")
    if given:
        return Path(given)
    out = tmp_path_factory.mktemp("pages")
    pipeline.build(chapters=["ch2"], out=out)
    return out / "report"


@pytest.fixture(scope="module")
def browser():
    if CHROMIUM is None:
        pytest.skip("chromium is not installed (apt-get install chromium)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        yield b
        b.close()


def _load(browser, url: str, ledger: bool) -> dict:
    ctx = browser.new_context(viewport={"width": 1400, "height": 1000})
    try:
        page = ctx.new_page()
        page.goto(url, wait_until="load")
        if ledger:
            page.wait_for_selector("body[data-ledger-ready]", timeout=60_000)
        # on a busy machine the load event can come before the first paint
        page.wait_for_function("performance.getEntriesByName('first-contentful-paint').length",
                               timeout=60_000)
        return page.evaluate("""() => {
            const fcp = performance.getEntriesByName('first-contentful-paint')[0];
            const ready = performance.getEntriesByName('ledger-ready')[0];
            return {fcp: fcp ? fcp.startTime : null, ready: ready ? ready.startTime : null};
        }""")
    finally:
        ctx.close()


@pytest.mark.parametrize("name", PAGES)
def test_bench_first_paint(benchmark, browser, report, name):
    path = report / name
    if not path.is_file():
        pytest.skip(f"{name} is not in {report}")
    ledger = name == "ledger.html"
    seen: list[dict] = []

    def once():
        seen.append(_load(browser, path.as_uri(), ledger))

    _load(browser, path.as_uri(), ledger)  # warm the file cache once
    benchmark.pedantic(once, rounds=ROUNDS, iterations=1)
    for key in ("fcp", "ready"):
        values = [s[key] for s in seen if s[key] is not None]
        if values:
            benchmark.extra_info[f"{key}_median_ms"] = round(statistics.median(values), 1)
            benchmark.extra_info[f"{key}_max_ms"] = round(max(values), 1)
    benchmark.extra_info["bytes"] = path.stat().st_size
    assert seen and all(s["fcp"] is not None for s in seen)
    if ledger:
        assert all(s["ready"] is not None for s in seen)
