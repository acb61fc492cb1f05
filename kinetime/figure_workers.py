"""The figures drawn in a worker process started at launch, while the retime runs.

matplotlib's import (about 0.4 s) and the drawing (about 0.45 s for the shipped example's four
figures) were a third of a whole ``kinetime retime``, and the retime leaves the second core free.
A worker forked before the retime's own imports (:class:`~kinetime.forking.Worker`) imports
matplotlib meanwhile, then draws the figures from their specs
(:func:`~kinetime.plots.figure_specs`: plain arrays, pickled) while the main process writes the
text files. The main process writes the PNG files (atomically, into its output stage); if the
worker is lost the figures are drawn in the main process, as they are wherever no worker can be
forked (:func:`~kinetime.forking.available`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from . import forking

if TYPE_CHECKING:  # the worker is forked before numpy is imported
    from .result import RetimeResult


def _preload() -> None:
    """In the worker: import what drawing needs, before any figure is asked for."""
    import matplotlib.backends.backend_agg  # noqa: F401
    import matplotlib.figure  # noqa: F401

    from . import plots  # noqa: F401


def _render(specs: list) -> dict[str, bytes]:
    from .plots import render

    return {spec.name: render(spec) for spec in specs}


class FigureWorker:
    """The worker that draws a run's figures (see the module's description); a context
    manager.

    Args:
        enabled: False starts no worker (``--no-plots``).
    """

    def __init__(self, enabled: bool = True) -> None:
        self.worker = forking.Worker(_preload) if enabled and forking.available() else None

    def __enter__(self) -> FigureWorker:
        return self

    def __exit__(self, *exc) -> None:
        if self.worker is not None:
            self.worker.close()

    def draw(self, result: RetimeResult) -> Callable[[], dict[str, bytes]]:
        """Start drawing ``result``'s figures; the returned call waits for their PNG content
        (name -> bytes), drawn in this process if there is no worker or it was lost."""
        from .plots import draw_plots, figure_specs

        if self.worker is None:
            return lambda: draw_plots(result)
        try:  # one message each way: the worker never waits to send while this one sends
            self.worker.submit(_render, figure_specs(result))
        except OSError:  # the worker is gone
            return lambda: draw_plots(result)

        def wait() -> dict[str, bytes]:
            try:
                return self.worker.receive()
            except forking.WorkerLost:
                return draw_plots(result)

        return wait
