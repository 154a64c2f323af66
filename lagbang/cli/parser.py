"""The ``lagbang`` command line: its parser, and joint values such as ``-60deg``."""

from __future__ import annotations

import argparse
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from .._budget import DEFAULT_MAX_TIME
from ..robot import EXAMPLE_ROBOTS
from ..search.effort import EFFORTS, PLAN_EFFORT

#: A joint value: a number, optionally with a ``deg`` or ``rad`` suffix.
_VALUE = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(deg|rad)?\s*$")
#: Tokens that argparse would take for options but that are meant as (negative) values.
_NEGATIVE = re.compile(r"^-\.?\d")


class _UsageError(Exception):
    """Bad command-line usage, reported in one line with exit status 2."""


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
        help=f"{PLAN_EFFORT} (default): coarse transcriptions seed the search, the first "
        "certified extremal ends it; quick: generated starts only; thorough: more coarse "
        "transcriptions and starts, every one taken, the fastest certified extremal kept "
        "(torque-only plans)",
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
