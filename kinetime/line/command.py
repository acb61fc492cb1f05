"""``kinetime line LINE.toml [LINE.toml ...]``: every robot of each line retimed to its period,
the presses phased, standard II checked beside the other robots; with ``--fastest``, the fastest
period first. Several files share one pool and end with one summary table.

Exit status as for ``kinetime retime``: 0 every robot of every line meets standards I-III, 1 a
standard failed somewhere (outputs written and marked), 2 bad input (nothing written).
"""

from __future__ import annotations

import argparse
import math
import sys
from contextlib import ExitStack
from dataclasses import replace
from pathlib import Path

from threadpoolctl import threadpool_limits

from ..errors import ConfigError
from ..files import OutputFolder, check_not_an_input
from ..ros.options import Exports, exports_from_args
from .model import Line

EXIT_OK, EXIT_FAILED_STANDARD = 0, 1


def out_dirs(args: argparse.Namespace, lines: list[Line]) -> list[Path]:
    """Each line's output folder: ``<stem>-retimed`` beside its file; ``--out`` is that folder
    for one file, and the folder that holds them for several."""
    if args.out is None:
        dirs = [ln.path.with_name(ln.path.stem + "-retimed") for ln in lines]
    elif len(lines) == 1:
        dirs = [args.out]
    else:
        dirs = [args.out / (ln.path.stem + "-retimed") for ln in lines]
    if len({d.resolve() for d in dirs}) < len(dirs):
        raise ConfigError(
            "two line files have the same name, so their outputs would share a folder; rename "
            "one or run them apart",
            "kinetime line",
        )
    for d, ln in zip(dirs, lines, strict=True):
        inputs = [ln.path, *ln.package_dirs]
        inputs += [p for r in ln.robots for p in (r.urdf, r.trajectory, r.cell.limits)]
        inputs += [die.mesh for st in ln.presses for die in (st.lower_die, st.upper_die) if die]
        check_not_an_input(d, inputs, "--out")
    return dirs


def run(args: argparse.Namespace, progress) -> int:
    """The command (``progress`` hears a short line per stage)."""
    from .executor import executor
    from .fastest import fastest_period
    from .outputs import write_line
    from .reader import line_cycles, read_line, resolve_line_inputs
    from .run import finish_line
    from .timeline import timeline_png, timetable

    if args.period is not None and not (math.isfinite(args.period) and args.period > 0):
        raise ConfigError(f"= {args.period} must be a positive number of seconds", "--period")
    extra = tuple(getattr(args, "package_dir", None) or ())
    for folder in extra:
        if not Path(folder).is_dir():
            raise ConfigError(f"{folder} is not a folder", "--package-dir")
    exports = exports_from_args(args)
    lines = [read_line(p) for p in args.lines]
    lines = [replace(ln, package_dirs=ln.package_dirs + extra) for ln in lines]
    cycles = [line_cycles(line) for line in lines]  # each CSV read once (but --fastest's trials)
    for line, read in zip(lines, cycles, strict=True):  # every input loaded and checked first
        resolve_line_inputs(line, read)
    for line in lines:
        _check_exports(exports, line, args.period)
    dirs = out_dirs(args, lines)
    with ExitStack() as stack:
        stack.enter_context(threadpool_limits(limits=1, user_api="blas"))  # as each retime
        folders = [stack.enter_context(OutputFolder(d)) for d in dirs]  # reserved up front
        if not args.no_plots:  # forked after this, the workers that draw start with matplotlib
            from .. import plots  # noqa: F401
        pool, width = stack.enter_context(executor(args.workers, args.scheduler))
        periods, fastest = [args.period] * len(lines), [None] * len(lines)
        if args.fastest:
            for i, line in enumerate(lines):
                found = fastest_period(line, pool, width, args.period, progress)
                periods[i], fastest[i] = found.period, found.as_dict()
                progress(f"{line.path}: fastest period {found.period:.4f} s ({found.binding})")
        pending = _submitted(lines, periods, cycles, pool, width, progress)
        results = []
        for p, folder in zip(pending, folders, strict=True):
            result = finish_line(p, progress, figures=not args.no_plots)
            done = fastest[len(results)]
            drawing = None if args.no_plots else pool.submit(timeline_png, timetable(result))
            text = write_line(result, folder, progress, plots=not args.no_plots, fastest=done,
                              exports=exports, timeline=drawing)  # fmt: skip
            results.append(result)
            if not args.quiet:
                print(text, end="")
                print(f"kinetime: wrote {folder.final}")
    if len(results) > 1 and not args.quiet:
        print(summary(results, dirs))
    _print_notes(exports, results)
    for r in results:
        for name, key in r.failures()[:3]:
            print(f"kinetime: {r.line.path.name}: {name}: standard {key} fails", file=sys.stderr)
    return EXIT_OK if all(r.passed for r in results) else EXIT_FAILED_STANDARD


def _submitted(lines, periods, cycles, pool, width: int, progress) -> list:
    """Every line's retimes submitted (:func:`~kinetime.line.run.submit_line`), each said
    first (a pool of one runs them as they are submitted)."""
    from .run import line_period, own_periods, submit_line

    pending = []
    for line, period, read in zip(lines, periods, cycles, strict=True):
        period = line_period(line, own_periods(line, read), period)
        at_once = min(width, len(line.robots))
        progress(
            f"{line.path}: retiming {len(line.robots)} robots to {period:.4f} s ({at_once} at once)"
        )
        pending.append(submit_line(line, period, pool, read))
    return pending


def _check_exports(exports: Exports, line: Line, period: float | None) -> None:
    """Before any work: ``rosbags`` for ``--ros2``, and a controller file of enough rows at the
    line's period where it is known (not ``"auto"``)."""
    from ..ros.write import check_controller

    if exports.ros2:
        from ..ros.requirements import require_rosbags

        require_rosbags("--ros2")
    period = period if period is not None else line.period
    if exports.controller is not None and period is not None:
        check_controller(exports.controller, period)


def _print_notes(exports: Exports, results: list) -> None:
    """The controller file's drift at each line's period, on stderr."""
    if exports.controller is None:
        return
    from ..ros.write import check_controller

    for r in results:
        for note in check_controller(exports.controller, r.period, "--period"):
            print(f"kinetime: warning: {r.line.path}: {note}", file=sys.stderr)


def summary(results, dirs: list[Path]) -> str:
    """One row per line file."""
    rows = [
        f"{'line file':<28} {'period':>8} {'SPM':>7}  {'holds':<5} {'bottleneck':<12} "
        f"{'min clearance':>13}  output"
    ]
    for r, d in zip(results, dirs, strict=True):
        worst = min(
            (w for x in r.robots.values() if x.collision and (w := x.collision.sweep.worst)),
            key=lambda w: w.clearance - w.margin,
            default=None,
        )
        clr = f"{worst.clearance:13.4f}" if worst is not None else f"{'-':>13}"
        rows.append(
            f"{str(r.line.path):<28} {r.period:8.4f} {60 / r.period:7.3f}  "
            f"{'yes' if r.passed else 'no':<5} {r.bottleneck:<12} {clr}  {d}"
        )
    return "\n".join(rows)
