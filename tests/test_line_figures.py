"""A line robot's figures drawn in two parts (kinetime.line.figures): its retime's, drawn before
the line's check, and its check's interference diagram; together the figures of kinetime
retime's draw_plots, byte for byte and in its order."""

from __future__ import annotations

from helpers import ROOT

from kinetime.line import read_line
from kinetime.line.figures import check_figures, rendered, retime_specs
from kinetime.line.run import finish_line, submit_line
from kinetime.plots import draw_plots


def test_the_two_parts_are_the_figures_of_the_checked_robot():
    line = read_line(ROOT / "examples" / "line" / "line.toml")
    result = finish_line(submit_line(line), figures=True)
    assert set(result.figures) == set(result.robots)
    for name, checked in result.robots.items():
        whole = draw_plots(checked)
        # as the line run put them together: the retime's drawn first, the check's after
        assert list(result.figures[name]) == list(whole), name
        assert all(result.figures[name][k] == whole[k] for k in whole), name
        retimed = rendered(retime_specs(checked))
        inter = check_figures(checked)
        assert list(inter) == ["interference.png"], name  # its presses have upper dies
        assert "interference.png" not in retimed and len(retimed) >= 2, name
        parts = {**retimed, **inter}
        assert list(parts) == list(whole), name
        assert all(parts[k] == whole[k] for k in whole), name
