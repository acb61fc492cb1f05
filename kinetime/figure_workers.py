"""The figures drawn by a worker process started at launch, while the retime runs.

matplotlib's import and the drawing are a large part of a whole ``kinetime retime`` (see
benchmarks/README.md), and the retime leaves a second core free. A worker forked before the
retime's own imports (:class:`~kinetime.forking.Worker`, in the background: it gives way to the
retime and its second lanes, on idle cores only until the figures are asked for where it can be
given its share back) imports matplotlib meanwhile, then draws the figures from their specs
(:func:`~kinetime.plots.figure_specs`: plain arrays, pickled), half of them in a process it
forks then (so matplotlib is imported once, its pages shared); the main process writes the PNG
files (atomically, into its output stage). The specs are sent when the retime is done (the send
waits for a worker still importing), then the main process writes the text files while the
figures are drawn. If the worker is lost the figures are drawn in the main process, as they are
wherever no worker can be forked (:func:`~kinetime.forking.available`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from . import forking

if TYPE_CHECKING:  # the worker is forked before numpy is imported
    from .run.result import RetimeResult


def _preload() -> None:
    """In the worker: import what drawing needs, before any figure is asked for."""
    import matplotlib.backends.backend_agg  # noqa: F401
    import matplotlib.figure  # noqa: F401

    from . import plots  # noqa: F401


def _render(specs: list) -> dict[str, bytes]:
    from .plots import render

    return {spec.name: render(spec) for spec in specs}


def _render_split(specs: list, shares: list[list[int]]) -> dict[str, bytes]:
    """In the worker: draw the specs, the second share in a process forked from this one, with
    matplotlib imported and its fonts loaded once (the main process waits meanwhile)."""
    first, second = ([specs[i] for i in share] for share in shares)
    with forking.fork_call(lambda: _render(second), granted=True) as other:
        drawn = _render(first)
        drawn.update(other.result())
    return drawn


class FigureWorkers:
    """The worker that draws a run's figures (see the module's description); a context
    manager.

    Args:
        enabled: False starts no worker (``--no-plots``).
    """

    def __init__(self, enabled: bool = True) -> None:
        self.worker: forking.Worker | None = None
        if enabled and forking.available():
            try:
                self.worker = forking.Worker(_preload, background=True)
            except OSError:  # no fork now: the figures are drawn here
                self.worker = None

    def __enter__(self) -> FigureWorkers:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Stop the worker: after its answer, or mid-import after an error (bad input), or
        mid-answer after a fallback; it unwinds on the way (:meth:`forking.Worker.close`), and
        stops the process it forked."""
        if self.worker is not None:
            self.worker.close(kill=True)
            self.worker = None

    def draw(self, result: RetimeResult) -> Callable[[], dict[str, bytes]]:
        """Start drawing ``result``'s figures; the returned call waits for their PNG content
        (name -> bytes), drawn in this process if there is no worker or it was lost."""
        from .plots import draw_plots, figure_specs

        worker = self.worker
        if worker is None:
            return lambda: draw_plots(result)
        specs = figure_specs(result)
        # two shares of about equal panels: drawing them in a fresh process takes longer than
        # importing matplotlib, and the main process only waits then
        shares = forking.balanced([spec.panels for spec in specs], 2)
        try:  # one message each way: the worker never waits to send while this one sends
            worker.submit(_render_split, specs, shares)
        except Exception:  # noqa: BLE001 - the worker is gone (or would not take the specs)
            return lambda: draw_plots(result)

        def wait() -> dict[str, bytes]:
            try:
                drawn = worker.receive()
            except Exception:  # noqa: BLE001 - lost, or failed there (matplotlib's cache lock):
                return draw_plots(result)  # drawn here, where a real error shows as without it
            return {spec.name: drawn[spec.name] for spec in specs}  # in the specs' order

        return wait
