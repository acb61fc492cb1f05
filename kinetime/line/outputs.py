"""Write a line run's outputs into one folder, published as one step: ``line.json``,
``line.txt``, ``plots/timeline.png`` and one folder per robot with its usual outputs
(retimed.csv, report.json, report.txt, plots/; with ``--ros2`` its bag on the line's clock: its
cycle starts at its offset)."""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Future
from typing import TYPE_CHECKING

from ..files import OutputFolder, write_atomic, write_text_atomic
from ..report.document import report_json
from ..run.outputs import write_result, writing
from .report import line_dict, line_text
from .run import LineResult

if TYPE_CHECKING:
    from ..ros.options import Exports


def write_line(
    result: LineResult,
    folder: OutputFolder,
    progress: Callable[[str], None],
    *,
    plots: bool = True,
    fastest: dict | None = None,
    exports: Exports | None = None,
    timeline: Future | None = None,
) -> str:
    """Write every file into the folder's stage and publish it; return line.txt's text.
    ``exports``: each robot's ROS 2 and controller outputs (:mod:`~kinetime.ros`), its bag's
    clock the line's (the robot's cycle starting at its offset [s]). ``timeline``: the
    timeline being drawn (its PNG content, :func:`~kinetime.line.timeline.timeline_png`, in a
    worker while this writes the robots' files), else drawn here."""
    doc = line_dict(result, fastest)
    text = line_text(doc)
    with writing(folder):
        stage = folder.stage
        for name, robot in result.robots.items():
            say = lambda m, n=name: progress(f"{n}: {m}")  # noqa: E731
            write_result(
                robot,
                stage / name,
                say,
                plots=plots,
                figures=result.figures.get(name),
                exports=exports,
                start=result.line.robot(name).offset,
            )
        write_text_atomic(stage / "line.json", report_json(doc))
        write_text_atomic(stage / "line.txt", text)
        if plots:
            from .timeline import draw_timeline

            path = stage / "plots" / "timeline.png"
            if timeline is None:
                write_atomic(path, lambda p: draw_timeline(result, p))
            else:
                write_atomic(path, data=timeline.result())
    folder.publish()
    return text
