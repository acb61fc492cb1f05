"""A line robot's figures, each drawn once: the motion and torque figures show its retime, which
the line's check does not change (it replaces standard II and the collision data alone), so
they are drawn as soon as the retime is in, in a worker, while the line chooses its offsets
and phases; the interference diagram shows the line's check, and is drawn with it.

A worker is sent the figures' specs (plain arrays, about 3 MB for a PR2), not the retime
(about 16 MB). A robot retimed again (the line's fallback) has its retime's figures drawn again
only when the line keeps that round. Both parts together are the figures ``kinetime retime``
draws (:func:`~kinetime.plots.draw_plots`), in its order.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from ..run.result import RetimeResult

if TYPE_CHECKING:
    from ..figure_specs import Spec


def retime_specs(result: RetimeResult) -> list[Spec]:
    """What the figures of the robot's retime show: every figure but the interference
    diagram."""
    from ..figure_specs import InterferenceSpec, figure_specs

    return [s for s in figure_specs(result) if not isinstance(s, InterferenceSpec)]


def rendered(specs: Sequence[Spec]) -> dict[str, bytes]:
    """The figures drawn (file name -> PNG content; a worker's task: matplotlib imported
    here, by :func:`~kinetime.plots.rendered`)."""
    from ..plots import rendered as draw

    return draw(specs)


def check_figures(result: RetimeResult) -> dict[str, bytes]:
    """The figures of the robot's check in the line (file name -> PNG content): its
    interference diagram, where its presses have upper dies (only that spec made)."""
    from ..figure_specs import interference_spec

    spec = interference_spec(result)
    return rendered([] if spec is None else [spec])
