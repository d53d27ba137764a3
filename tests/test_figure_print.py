"""``render_svg`` writes a figure whose panel legends it placed with one draw (``print_svg``)
instead of ``savefig``'s two: the bytes must be those ``savefig`` writes (reports/figures.py,
"Speed"), with a legend inside a panel, one moved outside (the figure widened) and a banner."""

from __future__ import annotations

import io

import pytest

from reports import figures
from tests.test_figure_layout import crowded_panel, limits_row, responses_grid


def _by_savefig(rec: dict) -> str:
    """What render_svg wrote before: savefig (a layout-only draw, then the real one)."""
    fid, title = str(rec.get("id", "?")), rec.get("title") or ""
    with figures._style():
        fig = figures._draw(rec)
        buf = io.StringIO()
        fig.savefig(buf, format="svg",
                    metadata={**figures.METADATA, "Title": f"{fid}: {title}" if title else fid})
    return figures._round_coordinates(buf.getvalue())


def _panel_legend_records() -> list[dict]:
    inside = responses_grid()
    for k, panel in enumerate(inside["panels"]):  # a label of its own: no shared legend
        panel["series"][0]["label"] = f"Proposed ({k})"
    simulated = crowded_panel()
    simulated.update(simulated=True, caption=figures.SIMULATION_CAPTION)
    return [inside, crowded_panel(), simulated, limits_row()]


@pytest.mark.parametrize("index", range(4))
def test_one_draw_gives_the_bytes_of_savefig(index):
    rec = _panel_legend_records()[index]
    with figures._style():
        _fig, laid_out = figures._draw_laid_out(rec)
    if index < 3:
        assert laid_out  # panel legends: the print_svg path is the one under test
    assert figures.render_svg(rec) == _by_savefig(rec)
