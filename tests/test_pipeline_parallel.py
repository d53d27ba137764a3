"""``--jobs``: the default (the usable cores), figures rendered in the worker processes, the
slowest studies first, and reports byte-identical to a serial (``--jobs 1``) build.

The fake studies (module-level, picklable) and claims are those of ``tests/test_pipeline.py``;
one test builds the real Chapter 2 both ways.
"""

from __future__ import annotations

import functools
import json
import multiprocessing
import os

import pytest

from reports import figures, pipeline
from reports.cli import build_parser
from reports.figures import FigureError
from reports.study import StudyOutput
from tests.test_pipeline import project, registry, spec, tree  # noqa: F401 (fixture)


def test_jobs_default_to_the_usable_cores(monkeypatch):
    args = build_parser(["build"]).parse_args(["build"])
    assert args.jobs is None  # resolved by pipeline.build
    assert build_parser(["build"]).parse_args(["build", "--jobs", "1"]).jobs == 1
    assert pipeline.usable_cores() == len(os.sched_getaffinity(0))
    monkeypatch.delattr(os, "sched_getaffinity")
    monkeypatch.setattr(os, "cpu_count", lambda: 3)
    assert pipeline.usable_cores() == 3
    monkeypatch.setattr(os, "cpu_count", lambda: None)
    assert pipeline.usable_cores() == 1


def test_the_costliest_studies_are_submitted_first(tmp_path):
    class Run:
        def __init__(self, key):
            self.key = key

    todo = [(Run(k), None) for k in ("a", "b", "c", "d", "e")]
    expected = {"a": 1.0, "b": 30.0, "d": 5.0}
    order = [r.key for r, _ in pipeline._costliest_first(todo, expected)]
    assert order == ["c", "e", "b", "d", "a"]  # unknown first (registered order), then LPT
    (tmp_path / "timings.json").write_text(
        '{"studies": {"ch5/x": {"computed_seconds": 12.5}, "ch5/y": {"computed_seconds": null},'
        ' "ch5/z": "junk"}}', encoding="utf-8")
    assert pipeline.expected_seconds(tmp_path) == {"ch5/x": 12.5}
    assert pipeline.expected_seconds(tmp_path / "none") == {}
    # a new build folder: the default build folder's times (only the start order uses them)
    assert pipeline.expected_seconds(tmp_path / "none", tmp_path) == {"ch5/x": 12.5}
    assert pipeline.expected_seconds(tmp_path, tmp_path / "none") == {"ch5/x": 12.5}


def _recording_renderer(monkeypatch, log):
    """Replace figures.render_svg by a wrapper (picklable by reference; the pool's workers are
    forked, so they run it too) that appends the rendering process's pid to ``log``."""
    monkeypatch.setattr(pipeline.cf, "ProcessPoolExecutor", functools.partial(
        pipeline.cf.ProcessPoolExecutor, mp_context=multiprocessing.get_context("fork")))
    original = figures.render_svg

    def render_svg(figure):
        with open(log, "a", encoding="utf-8") as f:
            f.write(f"{os.getpid()}\n")
        return original(figure)

    render_svg.__module__, render_svg.__qualname__ = "reports.figures", "render_svg"
    monkeypatch.setattr(figures, "render_svg", render_svg)


def _pids(log) -> list[int]:
    return [int(x) for x in log.read_text(encoding="utf-8").split()] if log.exists() else []


def study_gamma_figure(settings):
    out = StudyOutput()
    out.value("c8/a", 1.0)
    out.figure("Figure 8.9", "Two lines", [{"title": "(a)", "series": [
        {"label": "up", "x": [0, 1, 2], "y": [0, 1, 2]},
        {"label": "down", "x": [0, 1, 2], "y": [2, 1, 0], "style": "--"}]}])
    return out


def test_figures_render_in_the_workers_and_the_report_is_byte_identical(project, tmp_path,  # noqa: F811
                                                                        monkeypatch):
    reg = registry()
    reg["ch8"] = [spec("ch8", "gamma", study_gamma_figure)]
    project["registry"] = reg
    log = tmp_path / "pids"
    _recording_renderer(monkeypatch, log)
    serial = pipeline.build(jobs=1, **project)
    assert _pids(log) == [os.getpid()] * 2  # Figures 7.1 and 8.9, here
    first = tree(project["out"] / "report")
    log.unlink()
    project["out"] = tmp_path / "parallel"
    parallel = pipeline.build(jobs=2, **project)
    pids = _pids(log)
    assert len(pids) == 2 and os.getpid() not in pids  # in the workers, once each
    assert tree(project["out"] / "report") == first
    assert parallel.summary == serial.summary
    # the worker's SVG went to the figure cache: a rebuild draws nothing
    log.unlink()
    again = pipeline.build(jobs=2, **project)
    assert again.unchanged and not log.exists()
    (project["out"] / "report" / "index.html").write_text("edited", encoding="utf-8")
    rebuilt = pipeline.build(jobs=2, **project)
    assert not rebuilt.unchanged and rebuilt.figure_cache_hits == 2 and not log.exists()
    assert tree(project["out"] / "report") == first
    # studies cached, the figures not: they are drawn in the workers all the same
    for entry in (project["out"] / "cache").glob("*.json"):
        if isinstance(json.loads(entry.read_text(encoding="utf-8")).get("payload"), str):
            entry.unlink()
    (project["out"] / "report" / "index.html").write_text("edited", encoding="utf-8")
    redrawn = pipeline.build(jobs=2, **project)
    assert redrawn.cache_hits == 3 and redrawn.figure_cache_hits == 0
    pids = _pids(log)
    assert len(pids) == 2 and os.getpid() not in pids
    assert tree(project["out"] / "report") == first


def study_bad_figure(settings):
    out = StudyOutput()
    out.value("c8/a", 1.0)
    out.figure("Figure 8.9", "bad", [{"series": [{"x": [0, 1, 2], "y": [0, 1]}]}])
    return out


@pytest.mark.parametrize("jobs", [1, 2])
def test_a_malformed_figure_fails_the_same_way_in_a_worker(project, jobs):  # noqa: F811
    reg = registry()
    reg["ch8"] = [spec("ch8", "gamma", study_bad_figure)]
    project["registry"] = reg
    before = tree(project["out"] / "report") if (project["out"] / "report").exists() else {}
    with pytest.raises(FigureError, match="x has 3 values, y has 2"):
        pipeline.build(jobs=jobs, **project)
    assert (tree(project["out"] / "report") if (project["out"] / "report").exists()
            else {}) == before


@pytest.mark.slow
def test_chapter_2_is_byte_identical_with_one_and_two_jobs(tmp_path):
    serial = pipeline.build(chapters=["ch2"], jobs=1, use_cache=False, out=tmp_path / "one")
    parallel = pipeline.build(chapters=["ch2"], jobs=2, use_cache=False, out=tmp_path / "two")
    assert not serial.crashed and not parallel.crashed
    assert serial.summary == parallel.summary
    one, two = tree(tmp_path / "one" / "report"), tree(tmp_path / "two" / "report")
    assert any(name.endswith(".svg") for name in one)
    assert one == two
