"""Write a retime's outputs: every file into the reserved folder's stage, then the folder
published as one step (see :class:`~kinetime.files.OutputFolder`)."""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import ConfigError
from ..files import OutputFolder, write_text_atomic
from ..method.trajectory import format_csv
from ..report import report_dict, report_json, report_text
from .result import RetimeResult

if TYPE_CHECKING:
    from ..ros.options import Exports


def write_outputs(
    result: RetimeResult,
    folder: OutputFolder,
    progress: Callable[[str], None],
    *,
    plots: bool = True,
    html: bool = False,
    exports: Exports | None = None,
    processes: int = 1,
) -> str:
    """Write retimed.csv, report.json, report.txt (and plots/, playback.html, the ROS 2 and
    controller outputs) and publish the folder; return the report's text. ``processes``: 2
    draws the figures in this process and a forked one at once
    (:func:`~kinetime.plots.draw_plots`)."""
    with writing(folder):
        text = write_result(
            result, folder.stage, progress, plots=plots, html=html, exports=exports,
            processes=processes,
        )  # fmt: skip
    folder.publish()
    return text


@contextmanager
def writing(folder: OutputFolder) -> Iterator[None]:
    """Turn a failed write (no space left, a quota) into a one-line error; the stage is removed
    and the old folder kept."""
    try:
        yield
    except OSError as exc:
        reason = exc.strerror.lower() if exc.strerror else type(exc).__name__
        raise ConfigError(
            f"the outputs could not be written ({reason})", str(folder.final)
        ) from None


def write_result(
    result: RetimeResult,
    stage: Path,
    progress: Callable[[str], None],
    *,
    plots: bool = True,
    html: bool = False,
    figures: Mapping[str, bytes] | None = None,
    exports: Exports | None = None,
    start: float = 0.0,
    processes: int = 1,
) -> str:
    """Write one retime's files into the folder ``stage``; return the report's text.
    ``figures``: the figures already drawn (name -> PNG content, by a line's worker); default:
    drawn here, after the text files, on ``processes`` (:func:`~kinetime.plots.draw_plots`).
    ``exports``: the ROS 2 and controller outputs to write (:mod:`~kinetime.ros`), their clock
    starting at ``start`` [s] (a line's robot: its offset)."""
    doc = report_dict(result)
    text = report_text(doc)
    write_text_atomic(stage / "retimed.csv", format_csv(result.output))
    write_text_atomic(stage / "report.json", report_json(doc))
    write_text_atomic(stage / "report.txt", text)
    if plots:
        from ..plots import draw_plots, write_pngs

        drawn = draw_plots(result, processes) if figures is None else figures
        files = write_pngs(drawn, stage / "plots")
        progress(f"drew {len(files)} figures")
    if html:
        from ..view.replay import replay_of_result, standalone_html

        page = standalone_html(replay_of_result(result))
        write_text_atomic(stage / "playback.html", page)
        progress(f"wrote the standalone replay ({len(page) / 1e6:.1f} MB)")
    if exports is not None and exports.any:
        from ..ros.write import write_exports

        write_exports(result, stage, exports, progress, start)
    return text
