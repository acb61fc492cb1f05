"""Write a retime's outputs: every file into the reserved folder's stage, then the folder
published as one step (see :class:`~kinetime.files.OutputFolder`)."""

from __future__ import annotations

from collections.abc import Callable

from .errors import ConfigError
from .files import OutputFolder, write_text_atomic
from .report import report_dict, report_json, report_text
from .result import RetimeResult
from .trajectory import format_csv


def write_outputs(
    result: RetimeResult,
    folder: OutputFolder,
    progress: Callable[[str], None],
    *,
    plots: bool = True,
    html: bool = False,
) -> str:
    """Write retimed.csv, report.json, report.txt (and plots/, playback.html) and publish the
    folder; return the report's text."""
    doc = report_dict(result)
    text = report_text(doc)
    try:
        _write(result, doc, text, folder, progress, plots, html)
    except OSError as exc:  # no space left, a quota: the stage is removed, the old folder kept
        reason = exc.strerror.lower() if exc.strerror else type(exc).__name__
        raise ConfigError(
            f"the outputs could not be written ({reason})", str(folder.final)
        ) from None
    folder.publish()
    return text


def _write(result, doc, text, folder: OutputFolder, progress, plots: bool, html: bool) -> None:
    stage = folder.stage
    write_text_atomic(stage / "retimed.csv", format_csv(result.output))
    write_text_atomic(stage / "report.json", report_json(doc))
    write_text_atomic(stage / "report.txt", text)
    if plots:
        from .plots import write_plots

        files = write_plots(result, stage / "plots")
        progress(f"drew {len(files)} figures")
    if html:
        from .view.replay import replay_of_result, standalone_html

        page = standalone_html(replay_of_result(result))
        write_text_atomic(stage / "playback.html", page)
        progress(f"wrote the standalone replay ({len(page) / 1e6:.1f} MB)")
