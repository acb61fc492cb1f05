"""A line robot's figures, each drawn once: the motion and torque figures show its retime, which
the line's check does not change (it replaces standard II and the collision data alone), so
they are drawn as soon as the retime is in, in a worker, while the line chooses its offsets
and phases; the interference diagram shows the line's check, and is drawn with it.

A robot retimed again (the line's fallback) has its retime's figures drawn again only when the
line keeps that round. Both parts together are the figures ``kinetime retime`` draws
(:func:`~kinetime.plots.draw_plots`), in its order.
"""

from __future__ import annotations

from ..run.result import RetimeResult


def _drawn(result: RetimeResult, checked: bool) -> dict[str, bytes]:
    from ..figure_specs import InterferenceSpec, figure_specs
    from ..plots import render

    return {
        spec.name: render(spec)
        for spec in figure_specs(result)
        if isinstance(spec, InterferenceSpec) == checked
    }


def retime_figures(result: RetimeResult) -> dict[str, bytes]:
    """The figures of the robot's retime (file name -> PNG content): every one but the
    interference diagram (a worker's task)."""
    return _drawn(result, checked=False)


def check_figures(result: RetimeResult) -> dict[str, bytes]:
    """The figures of the robot's check in the line (file name -> PNG content): its
    interference diagram, where its presses have upper dies."""
    return _drawn(result, checked=True)
