"""Write a retime's outputs into its folder: each file whole or not at all."""

from __future__ import annotations

from collections.abc import Callable

from .files import staged_folder, write_text_atomic
from .job import Job
from .report import report_dict, report_json, report_text
from .result import RetimeResult
from .trajectory import format_csv


def write_outputs(
    result: RetimeResult,
    job: Job,
    progress: Callable[[str], None],
    *,
    plots: bool = True,
    html: bool = False,
) -> str:
    """Write retimed.csv, report.json, report.txt (and plots/, playback.html); return the text."""
    doc = report_dict(result)
    text = report_text(doc)
    with staged_folder(job.out_dir) as stage:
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
    progress(f"wrote {job.out_dir}")
    return text
