"""``lagbang play``, and the frames of a plan shown by meshcat (``play``, ``--html``)."""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np
import pinocchio as pin

from .._budget import time_budget
from ..exceptions import InvalidInputError, OutOfTime, RobotModelError
from ..plans import Plan
from ..plans.sampling import MAX_SAMPLES

#: Frames per second [1/s] of ``play`` and ``--html`` (of the plan's time, at ``--speed 1``).
FRAME_RATE = 60.0


def frame_step(plan: Plan, speed: float, option: str) -> float:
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


def write_plan_html(plan: Plan, path: str) -> None:
    from ..playback import write_html

    times, configurations = _motion(plan, frame_step(plan, 1.0, "--html"))
    write_html(path, plan.robot.model, _visual_model(plan), times, configurations)


def run_play(args: argparse.Namespace) -> int:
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
            times, configurations = _motion(loaded, frame_step(loaded, args.speed, "--speed"))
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
    from ..playback import play  # meshcat: only once there is something to play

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
