"""The ``lagbang`` command: plan a time-optimal motion, play a plan, list the thesis examples.

::

    lagbang plan ROBOT --start Q... --goal Q... [--start-velocity V...] [--goal-velocity V...]
                 [--gravity G] [--torque-limit L...] [--json F] [--csv F] [--dt DT]
                 [--html F] [--plot F.png] [--strict-limits]
    lagbang batch ROBOT QUERIES.csv --out RESULTS.jsonl [--scheduler ADDRESS] [--workers N]
                  [--gravity G] [--torque-limit L...] [--velocity-limit V...] [--max-time S]
    lagbang play PLAN.json [--speed S] [--once] [--unverified]
    lagbang examples [KEY...] [--no-seed]

``ROBOT`` is a URDF file or an example-robot-data name (:data:`lagbang.robot.EXAMPLE_ROBOTS`).
Joint values are given one per joint in the robot's joint order, in radians or
metres, or in degrees with a ``deg`` suffix: ``--goal -60deg 120deg``.

Exit status: 0 on success; 1 when the plan fails (solver did not reach the
goal, a joint limit is violated) or on an error; 2 on bad command-line usage;
130 on Ctrl-C and 143 on SIGTERM (an output being written is removed).
Errors are one line on stderr, never a traceback.

``--max-time`` is the budget of the whole command: the solve, the limit check,
and sampling, plotting and writing the outputs (``play``: loading and
re-checking the plan and sampling its frames). Outputs whose sample count would
exceed :data:`lagbang.plans.sampling.MAX_SAMPLES` are refused before anything is written.

``batch`` plans every row of a CSV file (format: :mod:`lagbang.batch.queries`)
on local processes or a Dask cluster, appending each result to a JSON Lines
file (:mod:`lagbang.batch.results`) as it arrives; run again, it resumes. Its
``--max-time`` is the budget of each query. It exits 0 once every query has a
result (failed ones included: the summary counts them).

``play`` re-checks the plan file on the robot it names (:meth:`lagbang.Plan.from_json`)
and plays only a plan that checks out (status ``certified``, no limit
violated); any other exits 1 saying what the re-check found, unless
``--unverified`` is given, which plays it after a one-line warning.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import re
import signal
import sys
import threading
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from types import FrameType
from typing import Any, NoReturn, TextIO

import numpy as np
import pinocchio as pin

from ._budget import DEFAULT_MAX_TIME, time_budget
from ._files import check_path
from .batch.command import run_batch
from .exceptions import InvalidInputError, LagbangError, OutOfTime, RobotModelError
from .plans import Plan
from .plans import plan as make_plan
from .plans.limits import joint_units
from .plans.motion import limit_message
from .plans.sampling import MAX_SAMPLES, sample_count
from .robot import EXAMPLE_ROBOTS, Robot
from .search.effort import EFFORTS
from .status import Status

#: A joint value: a number, optionally with a ``deg`` or ``rad`` suffix.
_VALUE = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(deg|rad)?\s*$")
#: Tokens that argparse would take for options but that are meant as (negative) values.
_NEGATIVE = re.compile(r"^-\.?\d")
#: Frames of the progress indicator.
_SPINNER = "|/-\\"
#: Frames per second [1/s] of ``play`` and ``--html`` (of the plan's time, at ``--speed 1``).
FRAME_RATE = 60.0


#: API argument names that are no English word, and the ``lagbang plan`` option of each.
_CLI_OPTIONS_BY_ARGUMENT = {
    "start_velocity": "--start-velocity",
    "goal_velocity": "--goal-velocity",
    "torque_limits": "--torque-limit",
    "max_time": "--max-time",
    "velocity_limits": "--velocity-limit",
}
#: The argument an :class:`InvalidInputError` names, and its option.
_CLI_OPTION_OF_NAME = {
    **_CLI_OPTIONS_BY_ARGUMENT,
    "start": "--start",
    "goal": "--goal",
    "gravity": "--gravity",
    "dt": "--dt",
    "workers": "--workers",
    "torque_limits lower": "--torque-limit",
    "torque_limits upper": "--torque-limit",
}
#: Phrases of library messages that only make sense in Python, and their CLI wording.
_CLI_PHRASES = {
    "torque_limits= (a number, one per actuated joint, or a (lower, upper) pair)": (
        "--torque-limit (one limit for all actuated joints, or one each)"
    ),
    "(torque_limits=...)": "(--torque-limit)",
    "(Plan.limit_violations lists them all)": "(--json writes them all)",
    " (give a (lower, upper) pair for asymmetric bounds)": "",
    "raise it or pass a guess": "raise it",
    "or pass a guess with more switches": "or raise --max-time",
}


class _UsageError(Exception):
    """Bad command-line usage, reported in one line with exit status 2."""


class _Terminated(BaseException):
    """SIGTERM, raised where the program is so that cleanups run (an output's temporary
    file is removed); a BaseException, as KeyboardInterrupt, so no ``except Exception``
    swallows it."""


def _terminate(signum: int, frame: FrameType | None) -> NoReturn:
    raise _Terminated


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        raise _UsageError(f"{self.prog}: {message} (see {self.prog} --help)")


def joint_value(text: str) -> float:
    """Parse ``"1.5"``, ``"-60deg"``, ``"0.2rad"`` into radians or metres.

    Raises
    ------
    argparse.ArgumentTypeError
        If ``text`` is not a number with an optional ``deg``/``rad`` suffix.
    """
    match = _VALUE.match(text)
    if match is None:
        raise argparse.ArgumentTypeError(
            f"{text.strip()!r} is not a joint value; write a number in rad or m "
            "(e.g. 1.57 or -0.2) or degrees with a deg suffix (e.g. -60deg)"
        )
    value = float(match.group(1))
    return float(np.deg2rad(value)) if match.group(2) == "deg" else value


def _protect_values(argv: Sequence[str]) -> list[str]:
    """Keep negative joint values such as ``-60deg`` from being read as options.

    argparse treats any token starting with ``-`` that is not a plain number as
    an option; a leading space makes it a value, and :func:`joint_value` strips it.
    """
    return [f" {arg}" if _NEGATIVE.match(arg) else arg for arg in argv]


def _robot_options(parser: argparse.ArgumentParser) -> None:
    """ROBOT and the options that change the robot or the motion, of ``plan`` and ``batch``."""
    parser.add_argument(
        "robot",
        metavar="ROBOT",
        help=f"URDF file, or an example-robot-data name: {', '.join(sorted(EXAMPLE_ROBOTS))}",
    )
    parser.add_argument(
        "--gravity", type=float, metavar="G", help="gravity magnitude along -z [m/s²]"
    )
    parser.add_argument(
        "--torque-limit",
        nargs="+",
        type=float,
        metavar="L",
        help="symmetric torque limits [N·m or N]: one for all actuated joints or one each "
        "(default: the URDF effort limits)",
    )
    parser.add_argument(
        "--velocity-limit",
        nargs="+",
        metavar="V",
        help="joint speed limits the motion must hold [rad/s or m/s]: 'urdf' for the URDF's "
        "<limit velocity>, or one number per joint ('inf': unbounded); default: torque "
        "limits only, the URDF speed limits are only checked",
    )


def _batch_parser(commands: Any) -> None:
    """The ``batch`` subcommand."""
    batch = commands.add_parser(
        "batch",
        help="plan every motion of a CSV file, on local processes or a Dask cluster",
        description="Plan every row of QUERIES.csv (columns start_<joint>, goal_<joint>, "
        "optionally start_velocity_<joint>, goal_velocity_<joint> and max_time; see "
        "docs/batch.md), appending each result to RESULTS.jsonl as it arrives. Run again, "
        "it plans only the queries RESULTS.jsonl does not hold yet.",
        allow_abbrev=False,
    )
    _robot_options(batch)
    batch.add_argument("queries", metavar="QUERIES.csv", help="the queries, one per row")
    batch.add_argument(
        "--out", required=True, metavar="RESULTS.jsonl", help="results file (JSON Lines)"
    )
    batch.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help='a Dask scheduler (tcp://host:8786) to run on; needs pip install "lagbang[cluster]"',
    )
    batch.add_argument(
        "--workers", type=int, metavar="N", help="local worker processes (default: every core)"
    )
    batch.add_argument(
        "--max-time",
        type=float,
        default=DEFAULT_MAX_TIME,
        metavar="S",
        help=f"wall-time budget of each query [s] (default {DEFAULT_MAX_TIME:g}; a "
        "max_time column overrides it per row)",
    )


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``lagbang`` command."""
    parser = _Parser(
        prog="lagbang",
        description="Time-optimal bang-bang joint torques for URDF manipulators.",
        allow_abbrev=False,
    )
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    planner = commands.add_parser(
        "plan",
        help="plan a time-optimal motion between two joint configurations",
        description="Plan a time-optimal bang-bang motion from --start to --goal (at rest "
        "unless velocities are given). Joint values: one per joint in the robot's joint "
        "order, in rad or m, or in degrees with a deg suffix (-60deg).",
        allow_abbrev=False,
    )
    _robot_options(planner)
    values: dict[str, Any] = {"nargs": "+", "type": joint_value, "metavar": "Q"}
    planner.add_argument("--start", required=True, help="start positions", **values)
    planner.add_argument("--goal", required=True, help="goal positions", **values)
    rates: dict[str, Any] = {"nargs": "+", "type": joint_value, "metavar": "V", "default": None}
    planner.add_argument("--start-velocity", help="start velocities [rad/s, m/s]", **rates)
    planner.add_argument("--goal-velocity", help="goal velocities [rad/s, m/s]", **rates)
    # outputs as typed (Path("") would be "."), checked by check_path before the solve
    planner.add_argument("--json", metavar="FILE", help="write the plan as JSON")
    planner.add_argument("--csv", metavar="FILE", help="write sampled t, q, v, tau")
    planner.add_argument(
        "--dt", type=float, default=0.001, metavar="DT", help="CSV sample step [s] (0.001)"
    )
    planner.add_argument("--html", metavar="FILE", help="write an offline meshcat animation")
    planner.add_argument("--plot", metavar="FILE", help="write a figure (states, torques, ...)")
    planner.add_argument(
        "--max-time",
        type=float,
        default=DEFAULT_MAX_TIME,
        metavar="S",
        help=f"wall-time budget of the whole command [s] (default {DEFAULT_MAX_TIME:g}): "
        "when the solve spends it the best plan so far is reported, with a status that says "
        "so; outputs that cannot be written in what is left are an error",
    )
    planner.add_argument(
        "--effort",
        choices=sorted(EFFORTS),
        default="quick",
        help="quick (default): the first certified extremal ends the search; thorough: "
        "more starts, every one taken, the fastest certified extremal kept (torque-only "
        "plans)",
    )
    planner.add_argument(
        "--strict-limits",
        action="store_true",
        help="fail, writing nothing, if a joint position or velocity limit is violated",
    )
    _batch_parser(commands)
    player = commands.add_parser(
        "play",
        help="play a plan file in a live meshcat viewer",
        description="Play a plan written by `lagbang plan --json` in a meshcat viewer in "
        "your browser, looping until Ctrl-C.",
        allow_abbrev=False,
    )
    player.add_argument("plan", type=Path, metavar="PLAN.json")
    player.add_argument("--speed", type=float, default=1.0, help="playback rate (1 = real time)")
    player.add_argument("--once", action="store_true", help="play once instead of looping")
    player.add_argument(
        "--max-time",
        type=float,
        default=DEFAULT_MAX_TIME,
        metavar="S",
        help=f"wall-time budget of loading and re-checking the plan and sampling its "
        f"frames [s] (default {DEFAULT_MAX_TIME:g})",
    )
    player.add_argument(
        "--unverified",
        action="store_true",
        help="play the plan even if re-checking it does not certify it (it misses its "
        "goal, violates a limit or was made for another robot); a warning says so",
    )
    examples = commands.add_parser(
        "examples",
        help="solve the thesis's examples and print the comparison table",
        description="Solve the examples of the thesis from its guesses and print its results "
        "next to ours (Markdown).",
        allow_abbrev=False,
    )
    examples.add_argument("keys", nargs="*", metavar="KEY", help="only these (e.g. 5.2 5.4a-1)")
    examples.add_argument(
        "--no-seed", action="store_true", help="skip the runs with the thesis's own method"
    )
    return parser


def load_robot(
    spec: str, gravity: float | None = None, torque_limits: Sequence[float] | None = None
) -> Robot:
    """The robot named by ``spec``: a URDF path, or an example-robot-data name.

    Raises
    ------
    RobotModelError
        If ``spec`` is neither an existing file nor a known name, or cannot be loaded.
    """
    limits = None if torque_limits is None else np.array(torque_limits, dtype=float)
    if limits is not None and limits.size == 1:
        limits = limits[0]
    if spec in EXAMPLE_ROBOTS and not Path(spec).exists():
        return Robot.from_example_robot_data(spec, gravity=gravity, torque_limits=limits)
    if not Path(spec).exists():
        raise RobotModelError(
            f"robot {spec!r} is neither a URDF file nor an example-robot-data name; give the "
            f"path of a .urdf file or one of {', '.join(sorted(EXAMPLE_ROBOTS))}"
        )
    return Robot.from_urdf(spec, gravity=gravity, torque_limits=limits)


@contextlib.contextmanager
def _progress(label: str, stream: TextIO) -> Iterator[Callable[[str], None]]:
    """Show a spinner, the elapsed time and the latest status line on a terminal ``stream``.

    Yields the function that sets the status line (the solver's ``progress``
    callback); on anything but a terminal nothing is shown.
    """
    latest = [""]
    if not stream.isatty():
        yield latest.append
        return
    done = threading.Event()
    start = time.monotonic()

    def spin() -> None:
        frame = 0
        while not done.wait(0.1):
            elapsed = time.monotonic() - start
            spinner = _SPINNER[frame % len(_SPINNER)]
            stream.write(f"\r\033[K{label} {spinner} {elapsed:.1f} s  {latest[-1]}")
            stream.flush()
            frame += 1
        stream.write("\r\033[K")
        stream.flush()

    thread = threading.Thread(target=spin, daemon=True)
    thread.start()
    try:
        yield latest.append
    finally:
        done.set()
        thread.join()


def _velocity_limits(values: list[str] | None) -> str | list[float] | None:
    """``--velocity-limit``'s value for :func:`lagbang.plan`'s ``velocity_limits``."""
    if values is None:
        return None
    if values == ["urdf"]:
        return "urdf"
    try:
        return [float(v) for v in values]
    except ValueError:
        raise _UsageError(
            f"--velocity-limit: expected 'urdf' or one number per joint, got {' '.join(values)}"
        ) from None


def _format_times(times: np.ndarray) -> str:
    return ", ".join(f"{t:.6g}" for t in times) if times.size else "(none)"


def summary(plan: Plan) -> str:
    """The readable report printed by ``lagbang plan``."""
    robot = plan.robot
    units = dict(zip(robot.joint_names, joint_units(robot)))
    width = max(len(name) for name in robot.joint_names)
    at_target = plan.solver_status == Status.AT_TARGET
    reached = plan.certificate is not None or at_target
    attempted = bool(np.all(np.isfinite(plan.terminal_error)))  # else nothing was simulated
    nearest = "" if reached else " of the nearest attempt, which misses the goal"
    solver = (
        f"solver: {plan.solver_status} after {plan.iterations} iterations, "
        f"{plan.wall_time:.2f} s, {plan.starts} start(s); terminal error "
        f"{np.linalg.norm(plan.terminal_error):.3g}"
    )
    if len(plan.extremals) > 1:
        solver += "; certified extremals found: " + ", ".join(
            f"{e.final_time:.6g} s ({e.structure})" for e in plan.extremals
        )
    if not attempted:
        return "\n".join(
            [
                f"robot: {robot.name} ({robot.urdf_path})",
                "final time: none (no start was simulated)",
                solver,
                "limits: not checked (there is no trajectory)",
                f"status: {plan.status}",
            ]
        )
    stays = " (the start is the goal: no motion)" if at_target else ""
    lines = [
        f"robot: {robot.name} ({robot.urdf_path})",
        f"final time{nearest}: {plan.final_time:.9g} s{stays}",
        solver,
    ]
    if plan.schedule.holds:
        lines.append(f"arcs (+/-: torque limit, V+/V-: speed limit, C: coasting){nearest}:")
        for name, arcs in plan.arcs.items():
            listing = ", ".join(f"{kind} until {end:.6g}" for kind, _, end in arcs)
            lines.append(f"  {name:<{width}}  {listing} s")
    else:
        lines.append(f"torques (bang-bang){nearest}:")
    for name, torque in ({} if plan.schedule.holds else plan.initial_torque).items():
        unit = "N" if units[name] == "m" else "N·m"
        lines.append(
            f"  {name:<{width}}  none (no motion)"
            if at_target
            else f"  {name:<{width}}  starts at {torque:+.6g} {unit}, switches at "
            f"{_format_times(plan.switch_times[name])} s"
        )
    certificate = plan.certificate
    if at_target:
        lines.append("certificate: not needed (t_f = 0 s cannot be beaten)")
    elif not reached:
        lines.append("certificate: none (no schedule reached the goal)")
    else:
        verdict = "ok" if certificate.ok else "NOT satisfied"
        lines.append(
            f"certificate: {verdict} (worst violation {certificate.worst_violation:.3g}): "
            f"{certificate.message}"
        )
    if not plan.limits_checked:
        lines.append(
            f"limits{nearest}: not checked (the trajectory could not be sampled in the time "
            "left: raise --max-time)"
        )
    elif plan.limit_violations:
        lines.append(f"limits{nearest}: VIOLATED: {for_cli(limit_message(plan))}")
    else:
        held = "" if plan.velocity_bounds is None else " (speeds: the limits it holds)"
        lines.append(
            f"limits{nearest}: every joint position and velocity stays within its URDF "
            f"limits{held}"
        )
    lines.append(f"status: {plan.status}")
    return "\n".join(lines)


def _run_plan(args: argparse.Namespace) -> int:
    started = time.monotonic()
    for option in ("json", "csv", "plot", "html"):  # before the solve, not after it
        if getattr(args, option) is not None:
            check_path(getattr(args, option), f"--{option}")
    if args.csv is not None:
        sample_count(0.0, args.dt, "--dt")  # a positive step
    robot = load_robot(args.robot, args.gravity, args.torque_limit)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # limit violations: in the summary
        with _progress("solving", sys.stderr) as report:
            result = make_plan(
                robot,
                args.start,
                args.goal,
                args.start_velocity,
                args.goal_velocity,
                velocity_limits=_velocity_limits(args.velocity_limit),
                strict_limits=args.strict_limits,
                progress=report,
                max_time=args.max_time,
                **({} if args.effort == "quick" else {"effort": args.effort}),
            )
    print(summary(result))
    # Refused up front, before anything is written: outputs with too many samples.
    if args.csv is not None:
        sample_count(result.final_time, args.dt, "--dt")
    if args.html is not None:
        _frame_step(result, 1.0, "--html")
    outputs: list[tuple[str, str, Callable[[], None]]] = []
    if args.json is not None:
        outputs.append(("--json", args.json, lambda: result.to_json(args.json)))
    if args.csv is not None:
        outputs.append(("--csv", args.csv, lambda: result.to_csv(args.csv, args.dt)))
    if args.plot is not None:
        outputs.append(("--plot", args.plot, lambda: _write_plot(result, args.plot)))
    if args.html is not None:
        outputs.append(("--html", args.html, lambda: _write_html(result, args.html)))
    left = max(args.max_time - (time.monotonic() - started), 0.0)
    for option, path, write in outputs:
        try:
            with time_budget(left):
                write()
        except OutOfTime as error:
            raise OutOfTime(
                f"the --max-time budget of {args.max_time:g} s ran out while writing "
                f"{option} {path} (t_f = {result.final_time:.6g} s); raise --max-time"
                + (" or --dt" if option == "--csv" else ""),
                error.max_time,
            ) from error
        print(f"wrote {path}")
        left = max(args.max_time - (time.monotonic() - started), 0.0)
    if not result.success:
        reason = f"the plan failed ({result.status}): {for_cli(result.message)}"
        print(f"lagbang plan: {reason}", file=sys.stderr)
        return 1
    return 0


def _run_batch(args: argparse.Namespace) -> int:
    if args.scheduler is not None and args.workers is not None:
        raise InvalidInputError(
            "--workers", "sizes the local pool, and a --scheduler's cluster has its own: give one"
        )
    robot = load_robot(args.robot, args.gravity, args.torque_limit)
    options = {"velocity_limits": _velocity_limits(args.velocity_limit), "max_time": args.max_time}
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


def _write_plot(plan: Plan, path: str) -> None:
    from .plans.plots import plot_plan, save_figure

    save_figure(plot_plan(plan), path)


def _frame_step(plan: Plan, speed: float, option: str) -> float:
    """The step [s] of plan time between frames of playback at ``speed``: 1/60 s of
    screen time, at least 100 frames; an error naming ``option`` when the frames would
    be more than :data:`MAX_SAMPLES`."""
    step = speed / FRAME_RATE
    if plan.final_time > 0.0:
        step = min(step, plan.final_time / 100.0)
    frames = plan.final_time / step
    if not frames <= MAX_SAMPLES:
        fix = (
            f"raise --speed to at least {plan.final_time * FRAME_RATE / MAX_SAMPLES:.3g}"
            if option == "--speed"
            else f"plan a motion shorter than {MAX_SAMPLES / FRAME_RATE:.3g} s"
        )
        raise InvalidInputError(
            option,
            f"the plan lasts {plan.final_time:.6g} s: {frames:.3g} frames at "
            f"{FRAME_RATE:g} per second, more than MAX_SAMPLES = {MAX_SAMPLES:,}; {fix}",
        )
    return step


def _motion(plan: Plan, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Sample times [s] every ``step`` [s] and Pinocchio configurations (N, nq) for playback."""
    times, q, _, _ = plan.sample(step)
    return times, np.array([plan.robot.configuration(row) for row in q])


def _visual_model(plan: Plan) -> pin.GeometryModel:
    """The robot's visual geometry, or an error saying why there is none."""
    if plan.robot.visual_model is None:
        raise RobotModelError(
            f"robot {plan.robot.name!r} has no visual model (its meshes were not found); "
            "fix the mesh paths in the URDF"
        )
    return plan.robot.visual_model


def _write_html(plan: Plan, path: str) -> None:
    from .playback import write_html

    times, configurations = _motion(plan, _frame_step(plan, 1.0, "--html"))
    write_html(path, plan.robot.model, _visual_model(plan), times, configurations)


def _run_play(args: argparse.Namespace) -> int:
    if not (math.isfinite(args.max_time) and args.max_time > 0.0):
        raise InvalidInputError("--max-time", f"must be a duration > 0 s, got {args.max_time!r}")
    if not (math.isfinite(args.speed) and args.speed > 0.0):
        raise InvalidInputError("--speed", f"must be a playback rate > 0, got {args.speed!r}")
    try:
        with time_budget(args.max_time):
            loaded = Plan.from_json(args.plan)
            if not (loaded.success or args.unverified):
                print(
                    f"lagbang play: {args.plan} does not check out ({loaded.status}): "
                    f"{loaded.message}; pass --unverified to play it anyway",
                    file=sys.stderr,
                )
                return 1
            times, configurations = _motion(loaded, _frame_step(loaded, args.speed, "--speed"))
    except OutOfTime as error:
        raise OutOfTime(
            f"the --max-time budget of {args.max_time:g} s ran out while loading and "
            f"re-checking {args.plan} and sampling its frames; raise --max-time or --speed",
            error.max_time,
        ) from error
    if not loaded.success:
        print(
            f"lagbang play: warning: playing an unverified plan: {args.plan} does not check "
            f"out ({loaded.status}): {loaded.message}",
            file=sys.stderr,
        )
    from .playback import play  # meshcat: only once there is something to play

    def announce(url: str) -> None:
        print(f"meshcat viewer: {url}  (Ctrl-C to stop)", flush=True)

    try:
        play(
            loaded.robot.model,
            _visual_model(loaded),
            times,
            configurations,
            loop=not args.once,
            speed=args.speed,
            on_ready=announce,
        )
    except KeyboardInterrupt:
        print("stopped")
    return 0


def _run_examples(args: argparse.Namespace) -> int:
    from .report import format_table, run_examples
    from .thesis import EXAMPLES, URDF_EXAMPLES

    known = [item.key for item in EXAMPLES + URDF_EXAMPLES]
    unknown = [key for key in args.keys if key not in known]
    if unknown:
        raise InvalidInputError("examples", f"unknown key(s) {unknown}; choose from {known}")
    with _progress("solving the thesis examples", sys.stderr):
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
        "plan": _run_plan,
        "batch": _run_batch,
        "play": _run_play,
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
            f"{_one_line(str(exc))}); please report it with the command that caused it",
            file=sys.stderr,
        )
        return 1
    finally:
        if main_thread:
            signal.signal(signal.SIGTERM, previous)


def _one_line(text: str) -> str:
    return " ".join(text.split())


def for_cli(text: str) -> str:
    """``text`` with the API's argument names replaced by the ``lagbang plan`` options."""
    for api, option in _CLI_PHRASES.items():
        text = text.replace(api, option)
    return re.sub(
        r"\b(" + "|".join(_CLI_OPTIONS_BY_ARGUMENT) + r")\b",
        lambda match: _CLI_OPTIONS_BY_ARGUMENT[match.group(1)],
        text,
    )


def error_text(exc: BaseException) -> str:
    """One line for ``exc``, naming ``lagbang plan``'s options instead of the API's arguments."""
    if isinstance(exc, InvalidInputError) and exc.name in _CLI_OPTION_OF_NAME:
        text = f"{_CLI_OPTION_OF_NAME[exc.name]}: {for_cli(exc.reason)}"
    else:
        text = for_cli(str(exc))
    return _one_line(text)
