"""The command line: ``kinetime retime [URDF] TRAJ.csv``, ``kinetime line LINE.toml`` and
``kinetime view``.

``build_parser()`` is kept apart from ``main(argv) -> int`` so tests call ``main([...])``. Heavy
libraries are imported inside the commands that need them. Exit status: 0 every standard holds,
1 it ran but a standard failed (outputs written and marked), 2 bad input or usage (one line on
stderr, nothing written), 3 an internal error (a bug: please report it).
"""

from __future__ import annotations

import argparse
import gc
import os
import signal
import sys
from pathlib import Path

from .errors import one_line  # light: paths printed as one line of plain text
from .progress import RunLines  # light: the run's lines on stderr
from .ros.options import add_ros_arguments  # light: the ROS 2 and controller options
from .termination import Terminated, terminate, terminated_by  # light: the stopping signals

EXIT_OK, EXIT_FAILED_STANDARD, EXIT_BAD_INPUT, EXIT_INTERNAL = 0, 1, 2, 3
#: Failing figures printed on stderr after a run (the report lists them all).
SHOWN_FAILURES = 3


class _Parser(argparse.ArgumentParser):
    """argparse with kinetime's error form: one line on stderr, the ``--help`` hint, exit 2."""

    def error(self, message: str):
        self.exit(EXIT_BAD_INPUT, f"kinetime: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="kinetime",
        description="Retime a feeder robot's cyclic trajectory to the press line's period, "
        "stretching time only outside the die areas.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    _add_retime(sub)
    _add_line(sub)
    _add_view(sub)
    return parser


def _add_retime(sub) -> None:
    r = sub.add_parser(
        "retime",
        usage="%(prog)s [URDF] TRAJ.csv [options]",
        help="retime a trajectory to the line period",
        description="Retime TRAJ.csv (robot-free: every column an independent axis) or, with a "
        "URDF first, the robot's task channels and redundant joints, with IK for the others.",
    )
    r.add_argument(
        "inputs",
        nargs="+",
        metavar="[URDF] TRAJ.csv",
        help="the robot's URDF (optional) and one trajectory CSV (or ROS 2 bag, see --topic)",
    )
    r.add_argument("--cell", type=Path, help="cell file (default: cell.toml beside the trajectory)")
    r.add_argument(
        "--robot",
        metavar="NAME",
        help="with --cell LINE.toml: retime that robot of the line alone, in the cell the line "
        "gives it (its presses, settings and the line's period)",
    )
    r.add_argument(
        "--line-period",
        type=float,
        metavar="S",
        help="line period P_S [s] (overrides the cell file)",
    )
    r.add_argument(
        "--die-area",
        action="append",
        metavar="START:END",
        default=None,
        help="die-area sample window, repeatable (overrides the cell file's die_areas)",
    )
    _add_retime_outputs(r)
    r.set_defaults(run=_cmd_retime)


def _add_retime_outputs(r) -> None:
    r.add_argument(
        "--out", type=Path, help="output folder (default: <traj>-retimed beside the input)"
    )
    r.add_argument(
        "--dt", type=float, metavar="S", help="output sample step [s] (default: the input's)"
    )
    r.add_argument(
        "--limits", type=Path, help="MoveIt joint_limits.yaml with max_acceleration/max_jerk"
    )
    r.add_argument("--redundant", metavar="A,B", help="redundant joints (overrides the cell file)")
    r.add_argument(
        "--tool", help="tool frame: a link (default: the end of the chain the CSV's joints drive)"
    )
    r.add_argument(
        "--task", metavar="x,z,pitch", help="task channels (default: what the robot moves)"
    )
    r.add_argument(
        "--package-dir",
        action="append",
        type=Path,
        default=[],
        help="where package:// URIs resolve",
    )
    r.add_argument(
        "--no-tune", action="store_true", help="use the given district parameters exactly"
    )
    r.add_argument(
        "--allocation",
        choices=_AllocationNames(),
        default=None,
        metavar="NAME",
        help="how each district's extra time is shared, one of the allocations registered in "
        "kinetime.allocation: %(choices)s (default best: per district the lowest f2 among the "
        "normal curve's finalists, the warp and the convex stretch that holds standards I and "
        "III; normal: the paper's curve, searched unless --no-tune, weighing each district's "
        "path-exact warp; convex: every district's stretch by sequential QPs; optimal: a "
        "jerk-optimal smooth shape; warp: every district warped)",
    )
    r.add_argument(
        "--html", action="store_true", help="also write playback.html, a standalone replay"
    )
    r.add_argument(
        "--max-samples",
        type=int,
        metavar="N",
        help="the most input or output samples, a bound on work and memory (default 250000)",
    )
    add_ros_arguments(r)
    _add_chatter(r)


def _add_chatter(r) -> None:
    """The figures and progress options of the commands that write outputs."""
    r.add_argument("--no-plots", action="store_true", help="do not draw the figures")
    r.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")
    r.add_argument("-v", "--verbose", action="store_true", help="more progress detail")


def _add_line(sub) -> None:
    ln = sub.add_parser(
        "line",
        usage="%(prog)s LINE.toml [LINE.toml ...] [options]",
        help="retime every robot of a press line to one period and check the line",
        description="Retime every robot of each line file to the line period, choose the "
        'presses\' "auto" phases for all their robots, and check standard II of every robot '
        "against its presses and the other robots on their own trajectories.",
    )
    ln.add_argument("lines", nargs="+", type=Path, metavar="LINE.toml", help="line file(s)")
    ln.add_argument(
        "--out",
        type=Path,
        help="output folder (default: <file>-retimed beside each file; with several files, the "
        "folder that holds one per file)",
    )
    ln.add_argument(
        "--period", type=float, metavar="S", help="line period [s] (overrides the line file)"
    )
    ln.add_argument(
        "--fastest",
        action="store_true",
        help="find the fastest line period at which every robot meets standards I-III (up to "
        "--period or the file's period) and write the outputs at it",
    )
    ln.add_argument(
        "--workers", type=int, metavar="N", help="local worker processes (default: the cores)"
    )
    ln.add_argument(
        "--package-dir",
        action="append",
        type=Path,
        default=[],
        help="where package:// URIs resolve (besides the line file's package_dirs)",
    )
    ln.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on an existing Dask distributed cluster (e.g. tcp://127.0.0.1:8786)",
    )
    add_ros_arguments(ln, retime=False)
    _add_chatter(ln)
    ln.set_defaults(run=_cmd_line)


def _add_view(sub) -> None:
    v = sub.add_parser(
        "view",
        help="play a retimed cycle in meshcat (live, or as one standalone HTML file)",
        description="Serve a meshcat viewer that loops the retimed cycle in real time with the "
        "cell (dies moving with their presses, neighbours at their time shift); Ctrl-C stops it.",
    )
    v.add_argument("urdf", type=Path, nargs="?", help="the robot's URDF")
    v.add_argument("retimed", type=Path, nargs="?", help="retimed.csv written by kinetime retime")
    v.add_argument(
        "--line",
        type=Path,
        metavar="DIR",
        help="replay a whole line: the folder kinetime line wrote (every press and robot on the "
        "line clock); no URDF or CSV then",
    )
    v.add_argument("--cell", type=Path, help="cell file (default: cell.toml beside the original)")
    v.add_argument("--original", type=Path, help="the original trajectory: shown as a ghost")
    v.add_argument("--html", type=Path, metavar="FILE", help="write a standalone replay, no server")
    v.add_argument("--tool", help="tool frame")
    v.add_argument("--package-dir", action="append", type=Path, default=[])
    v.add_argument("--seconds", type=float, help="stop after this long (default: until Ctrl-C)")
    v.add_argument("-v", "--verbose", action="store_true", help="tracebacks of internal errors")
    v.add_argument(
        "--host",
        default="127.0.0.1",
        help="the address the live viewer listens on (default 127.0.0.1: this machine only)",
    )
    v.set_defaults(run=_cmd_view)


class _AllocationNames:
    """The ``--allocation`` choices: the names in :data:`kinetime.allocation.ALLOCATIONS`, read
    only when argparse checks or lists them (the registry's modules load numpy)."""

    def __iter__(self):
        from .allocation import ALLOCATIONS

        return iter(list(ALLOCATIONS))

    def __contains__(self, name: object) -> bool:
        from .allocation import ALLOCATIONS

        return name in ALLOCATIONS


def main(argv: list[str] | None = None, *, one_shot: bool = False) -> int:
    """Run one command; its exit code. ``one_shot``: the process ends after it (see _settle)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    args.one_shot = one_shot
    from .errors import KinetimeError

    previous = {s: signal.signal(s, terminate) for s in (signal.SIGTERM, signal.SIGHUP)}
    try:
        code = args.run(args)
        sys.stdout.flush()  # here, where a closed pipe is caught, not at the interpreter's exit
        return code
    except KinetimeError as exc:
        print(f"kinetime: error: {one_line(str(exc))}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except MemoryError:
        lifted = _lifted_bound(args)
        if lifted is None:  # within the default bounds: a bug
            print("kinetime: internal error: MemoryError (please report it)", file=sys.stderr)
            return EXIT_INTERNAL
        print(
            f"kinetime: error: {lifted}: out of memory at this bound, raised above the default; "
            "lower it",
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
    except BrokenPipeError:  # the reader of stdout left (`| head`): stop quietly, as Unix tools
        _drop_stdout()
        return 128 + signal.SIGPIPE
    except KeyboardInterrupt:
        print("kinetime: interrupted", file=sys.stderr)
        return 130
    except Terminated as exc:
        return _stopped(exc)
    except Exception as exc:  # a bug, not the user's fault: one line unless -v
        if (stop := terminated_by(exc)) is not None:  # a library's cleanup failed on the way
            return _stopped(stop)
        if getattr(args, "verbose", False):
            raise
        print(
            f"kinetime: internal error: {type(exc).__name__}: {one_line(str(exc))[:500]} (rerun "
            "with -v for the traceback and please report it)",
            file=sys.stderr,
        )
        return EXIT_INTERNAL
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _stopped(stop: Terminated) -> int:
    """The exit of a run a signal stopped: one line, 128 + the signal."""
    print(f"kinetime: stopped by {signal.Signals(stop.signum).name}", file=sys.stderr)
    return 128 + stop.signum


def _drop_stdout() -> None:
    """Point stdout at /dev/null: the interpreter's last flush would meet the closed pipe."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, ValueError, OSError):  # not a file (a test's capture)
        return
    os.dup2(devnull := os.open(os.devnull, os.O_WRONLY), fd)
    os.close(devnull)


def _lifted_bound(args: argparse.Namespace) -> str | None:
    """``--max-samples N`` when the user raised it above the default, else None."""
    from .method.trajectory import MAX_SAMPLES

    given = getattr(args, "max_samples", None)
    return f"--max-samples {given}" if given is not None and given > MAX_SAMPLES else None


def _cmd_retime(args: argparse.Namespace) -> int:
    from .files import OutputFolder
    from .run.job import job_from_args
    from .run.outputs import write_outputs

    _settle(args)  # the compute's modules imported
    progress = RunLines(args.quiet, args.verbose)
    job = job_from_args(args)
    _settle(args)  # the robot read
    progress(f"read {job.trajectory_path} ({job.trajectory.n_samples} samples)")
    with OutputFolder(job.out_dir) as folder:  # checked and locked before any stage runs
        result = job.run(progress)
        _settle(args)  # the result
        plots, exports = not args.no_plots, job.exports
        from .line.executor import default_workers

        text = write_outputs(
            result, folder, progress, plots=plots, html=args.html, exports=exports,
            processes=min(2, default_workers()),  # the command's one thread: two cores if any
        )  # fmt: skip
    if not args.quiet:
        print(text, end="")
        print(f"kinetime: wrote {one_line(str(job.out_dir))}")
    from .allocation.verdict import result_failures  # the figures that failed, on stderr

    for warning in result.warnings + job.notes:
        print(f"kinetime: warning: {one_line(warning)}", file=sys.stderr)
    failed = result_failures(result.standards, result.die_move, result.path_speed)
    for line in failed[:SHOWN_FAILURES]:
        kind = "standard" if line.partition(":")[0] in ("I", "II", "III") else "bound:"
        print(f"kinetime: {kind} {line}", file=sys.stderr)
    if len(failed) > SHOWN_FAILURES:
        print(f"kinetime: and {len(failed) - SHOWN_FAILURES} more in report.txt", file=sys.stderr)
    return EXIT_OK if result.passed else EXIT_FAILED_STANDARD


def _settle(args: argparse.Namespace) -> None:
    """In a one-shot process, freeze (``gc.freeze``) what lives to the exit (the modules, the
    robot, the result): each full collection walks every tracked object (TIAGo's: 0.27-0.49 s
    in all, 0.11-0.15 s frozen)."""
    if args.one_shot:
        gc.freeze()


def _cmd_line(args: argparse.Namespace) -> int:
    from .line.command import run

    if args.workers is not None and args.scheduler is not None:
        from .errors import ConfigError

        raise ConfigError("give --workers or --scheduler, not both", "kinetime line")
    return run(args, RunLines(args.quiet, args.verbose))


def _cmd_view(args: argparse.Namespace) -> int:
    from .errors import ConfigError

    if args.line is not None:
        if args.urdf is not None or args.retimed is not None:
            raise ConfigError(
                "give --line DIR alone, without a URDF or CSV (see kinetime view --help)",
                "kinetime view",
            )
        from .view.command import view_line

        return view_line(args)
    if args.urdf is None or args.retimed is None:
        raise ConfigError(
            "needs URDF and retimed.csv, or --line DIR for a whole line (see kinetime view --help)",
            "kinetime view",
        )
    from .view.command import view

    return view(args)


def command() -> None:
    """The ``kinetime`` command: :func:`main` (one-shot), then its exit code. The run's objects
    are frozen first: the exit's collection would walk them (TIAGo 0.42-0.47 s, 0.07 frozen)."""
    code = main(one_shot=True)
    gc.freeze()
    sys.exit(code)


if __name__ == "__main__":  # pragma: no cover
    command()
