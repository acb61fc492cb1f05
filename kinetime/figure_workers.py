"""The figures drawn by a worker process started at launch, while the retime runs.

matplotlib's import and the drawing are a large part of a whole ``kinetime retime`` (see
benchmarks/README.md), and the retime leaves a second core free. A worker forked before the
retime's own imports (:class:`~kinetime.forking.Worker`, in the background: it gives way to the
retime and its second lanes) imports matplotlib meanwhile, then draws
the figures from their specs (:func:`~kinetime.plots.figure_specs`: plain arrays, pickled); the
main process writes the PNG files (atomically, into its output stage). The specs are sent when
the retime is done (the send waits for a worker still importing), then the main process writes
the text files while the figures are drawn. If the worker is lost the figures are drawn in the
main process, as they are wherever no worker can be forked (:func:`~kinetime.forking.available`).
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


#: Worker processes that draw, sharing the figures out by their panels: drawing them in a fresh
#: process takes longer than importing matplotlib, and the main process only waits then.
WORKERS = 2


class FigureWorkers:
    """The workers that draw a run's figures (see the module's description); a context
    manager.

    Args:
        enabled: False starts no worker (``--no-plots``).
    """

    def __init__(self, enabled: bool = True) -> None:
        self.workers: list[forking.Worker] = []
        if enabled and forking.available():
            try:
                for _ in range(WORKERS):
                    self.workers.append(forking.Worker(_preload, background=True))
            except OSError:  # no fork now: the figures are drawn here
                self.close()

    def __enter__(self) -> FigureWorkers:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Stop the workers: after their answers, or mid-import after an error (bad input), or
        mid-answer after a fallback; they unwind on the way (:meth:`forking.Worker.close`)."""
        for worker in self.workers:
            worker.close(kill=True)
        self.workers = []

    def draw(self, result: RetimeResult) -> Callable[[], dict[str, bytes]]:
        """Start drawing ``result``'s figures; the returned call waits for their PNG content
        (name -> bytes), drawn in this process if there is no worker or one was lost."""
        from .plots import draw_plots, figure_specs

        if not self.workers:
            return lambda: draw_plots(result)
        specs = figure_specs(result)
        shares = forking.balanced([spec.panels for spec in specs], len(self.workers))
        try:  # one message each way: a worker never waits to send while this one sends
            for worker, share in zip(self.workers, shares, strict=True):
                worker.submit(_render, [specs[i] for i in share])
        except Exception:  # noqa: BLE001 - a worker is gone (or would not take the specs)
            return lambda: draw_plots(result)

        def wait() -> dict[str, bytes]:
            try:
                drawn = {}
                for worker in self.workers:
                    drawn.update(worker.receive())
            except Exception:  # noqa: BLE001 - lost, or failed there (matplotlib's cache lock):
                return draw_plots(result)  # drawn here, where a real error shows as without it
            return {spec.name: drawn[spec.name] for spec in specs}  # in the specs' order

        return wait
