"""``lagbang plan``: plan a motion, print its summary and write its outputs."""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from collections.abc import Callable

import numpy as np

from .._budget import time_budget
from .._files import check_path
from ..exceptions import OutOfTime
from ..plans import Plan
from ..plans import plan as make_plan
from ..plans.limits import joint_units
from ..plans.motion import limit_message
from ..plans.sampling import sample_count
from ..status import Status
from .messages import for_cli
from .play import frame_step, write_plan_html
from .progress import progress
from .robot import load_robot, velocity_limits


def _format_times(times: np.ndarray) -> str:
    return ", ".join(f"{t:.6g}" for t in times) if times.size else "(none)"


def _simulated(plan: Plan) -> bool:
    """Whether the plan has a trajectory: a failed search that simulated no start has a
    placeholder schedule and an infinite terminal error."""
    return bool(np.all(np.isfinite(plan.terminal_error)))


def summary(plan: Plan) -> str:
    """The readable report printed by ``lagbang plan``."""
    robot = plan.robot
    units = dict(zip(robot.joint_names, joint_units(robot)))
    width = max(len(name) for name in robot.joint_names)
    at_target = plan.solver.status == Status.AT_TARGET
    reached = plan.certificate is not None or at_target
    attempted = _simulated(plan)
    nearest = "" if reached else " of the nearest attempt, which misses the goal"
    solver = (
        f"solver: {plan.solver.status} after {plan.solver.iterations} iterations, "
        f"{plan.solver.wall_time:.2f} s, {plan.starts} start(s); terminal error "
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


def run_plan(args: argparse.Namespace) -> int:
    started = time.monotonic()
    for option in ("json", "csv", "plot", "html"):  # before the solve, not after it
        if getattr(args, option) is not None:
            check_path(getattr(args, option), f"--{option}")
    if args.csv is not None:
        sample_count(0.0, args.dt, "--dt")  # a positive step
    robot = load_robot(args.robot, args.gravity, args.torque_limit)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # limit violations: in the summary
        with progress("solving", sys.stderr) as report:
            result = make_plan(
                robot,
                args.start,
                args.goal,
                args.start_velocity,
                args.goal_velocity,
                velocity_limits=velocity_limits(args.velocity_limit),
                strict_limits=args.strict_limits,
                progress=report,
                max_time=args.max_time,
                **({} if args.effort is None else {"effort": args.effort}),
            )
    print(summary(result))
    requested = [
        option
        for option, path in (("--json", args.json), ("--csv", args.csv), ("--plot", args.plot),
                             ("--html", args.html))
        if path is not None
    ]  # fmt: skip
    if requested and not _simulated(result):
        print(
            f"lagbang plan: no start was simulated within --max-time {args.max_time:g} s, so "
            f"there is no trajectory: {', '.join(requested)} not written; raise --max-time "
            "(or, if the motion should be quick, check the model's masses and torque limits)",
            file=sys.stderr,
        )
        return 1
    # Refused up front, before anything is written: outputs with too many samples.
    if args.csv is not None:
        sample_count(result.final_time, args.dt, "--dt")
    if args.html is not None:
        frame_step(result, 1.0, "--html")
    outputs: list[tuple[str, str, Callable[[], None]]] = []
    if args.json is not None:
        outputs.append(("--json", args.json, lambda: result.to_json(args.json)))
    if args.csv is not None:
        outputs.append(("--csv", args.csv, lambda: result.to_csv(args.csv, args.dt)))
    if args.plot is not None:
        outputs.append(("--plot", args.plot, lambda: _write_plot(result, args.plot)))
    if args.html is not None:
        outputs.append(("--html", args.html, lambda: write_plan_html(result, args.html)))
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


def _write_plot(plan: Plan, path: str) -> None:
    from ..plans.plots import plot_plan, save_figure

    save_figure(plot_plan(plan), path)
