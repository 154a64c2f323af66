"""The entry point of the ``lagbang`` command, :func:`main`: parse, dispatch to the
command's module, and turn every failure into one line and an exit status."""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from collections.abc import Sequence
from types import FrameType
from typing import NoReturn

from ..batch.command import run_batch
from ..exceptions import InvalidInputError, LagbangError
from .messages import error_text, one_line
from .parser import _protect_values, _UsageError, build_parser
from .plan import run_plan
from .play import run_play
from .progress import progress
from .robot import load_robot, velocity_limits


class _Terminated(BaseException):
    """SIGTERM, raised where the program is so that cleanups run (an output's temporary
    file is removed); a BaseException, as KeyboardInterrupt, so no ``except Exception``
    swallows it."""


def _terminate(signum: int, frame: FrameType | None) -> NoReturn:
    raise _Terminated


def _run_batch(args: argparse.Namespace) -> int:
    if args.scheduler is not None and args.workers is not None:
        raise InvalidInputError(
            "--workers", "sizes the local pool, and a --scheduler's cluster has its own: give one"
        )
    robot = load_robot(args.robot, args.gravity, args.torque_limit)
    options = {"velocity_limits": velocity_limits(args.velocity_limit), "max_time": args.max_time}
    summary = run_batch(
        robot,
        args.queries,
        args.out,
        options,
        scheduler=args.scheduler,
        workers=args.workers,
        stream=sys.stderr,
    )
    print(summary.describe(args.out))
    return 0


def _run_examples(args: argparse.Namespace) -> int:
    from ..report import format_table, run_examples
    from ..thesis import EXAMPLES, URDF_EXAMPLES

    known = [item.key for item in EXAMPLES + URDF_EXAMPLES]
    unknown = [key for key in args.keys if key not in known]
    if unknown:
        raise InvalidInputError("examples", f"unknown key(s) {unknown}; choose from {known}")
    with progress("solving the thesis examples", sys.stderr):
        rows = run_examples(args.keys or None, seed=not args.no_seed)
    print(format_table(rows))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``lagbang`` command with ``argv`` (default ``sys.argv[1:]``); return the status."""
    arguments = list(sys.argv[1:] if argv is None else argv)
    try:
        args = build_parser().parse_args(_protect_values(arguments))
    except _UsageError as exc:
        print(exc, file=sys.stderr)
        return 2
    except SystemExit as exc:  # --help
        return int(exc.code or 0)
    runner = {
        "plan": run_plan,
        "batch": _run_batch,
        "play": run_play,
        "examples": _run_examples,
    }[args.command]
    main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _terminate) if main_thread else None
    try:
        return runner(args)
    except (LagbangError, OSError, FloatingPointError) as exc:  # the last: a diverging arc
        print(f"lagbang {args.command}: error: {error_text(exc)}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"lagbang {args.command}: interrupted", file=sys.stderr)
        return 130
    except _Terminated:
        print(f"lagbang {args.command}: terminated", file=sys.stderr)
        return 128 + signal.SIGTERM
    except Exception as exc:  # a bug: one line, never a traceback
        print(
            f"lagbang {args.command}: internal error ({type(exc).__name__}: "
            f"{one_line(str(exc))}); please report it with the command that caused it",
            file=sys.stderr,
        )
        return 1
    finally:
        if main_thread:
            signal.signal(signal.SIGTERM, previous)
