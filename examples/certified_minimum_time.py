"""Minimum time with a Pontryagin certificate: the thesis's Ex. 3.1 and a UR5 motion.

1. Ex. 3.1's "severe chatter" guess (5 switches) on the double integrator: the
   thesis's method drives the terminal error to zero but keeps the chatter;
   :func:`lagbang.certify` rejects that schedule and says where the control is
   on the wrong bound. :func:`lagbang.minimum_time` from the same guess, and from
   no guess, finds the one-switch optimum t_f = 1 + 2 sqrt(1.5) s (Ex. 2.1).
2. A UR5 shoulder motion with gravity, from no guess: the structure found, the
   certificate, and (with ``--html FILE``) an offline playback page.

Run from the repository root::

    python examples/certified_minimum_time.py [--html ur5.html]
"""

import argparse
import math

import numpy as np

import lagbang
from lagbang import thesis
from lagbang.playback import write_html


def chatter_and_optimum() -> None:
    ex = thesis.example("3.1-2")
    system = ex.system()
    solved = lagbang.solve_switching_times(system, ex.x0, ex.target, ex.guess)
    print(
        f"Ex. 3.1, thesis method: t_f = {solved.schedule.final_time:.6f} s with "
        f"{solved.schedule.switch_counts[0]} switches, terminal error "
        f"{np.linalg.norm(solved.terminal_error):.1e}"
    )
    certificate = lagbang.certify(system, ex.x0, solved.schedule, target=ex.target)
    (check,) = certificate.control_checks
    wrong = ", ".join(f"[{a:.4f}, {b:.4f}]" for a, b in check.violation_intervals)
    print(
        f"  certificate ok: {certificate.ok}; on the wrong bound on {wrong} s "
        f"(worst sigma/scale {certificate.worst_violation:.3f})"
    )
    exact = 1.0 + 2.0 * math.sqrt(1.5)
    for label, guess in (("the same guess", ex.guess), ("no guess", None)):
        result = lagbang.minimum_time(system, ex.x0, ex.target, guess)
        print(
            f"  minimum_time from {label}: {result.status}, t_f = {result.final_time:.10f} s "
            f"(exact {exact:.10f}, error {abs(result.final_time - exact):.1e}), "
            f"{result.structure}, {result.wall_time * 1e3:.1f} ms"
        )


def ur5_motion(html: str | None) -> None:
    robot = lagbang.Robot.from_example_robot_data("ur5")
    q0 = np.zeros(6)
    q1 = np.deg2rad([30.0, -20.0, 0.0, 0.0, 0.0, 0.0])
    x0 = np.concatenate([q0, np.zeros(6)])
    target = np.concatenate([q1, np.zeros(6)])
    result = lagbang.minimum_time(robot, x0, target)
    print(
        f"UR5 shoulder 30 deg, lift -20 deg, from no guess: {result.status}, "
        f"t_f = {result.final_time:.6f} s in {result.wall_time:.2f} s, "
        f"{result.rounds} round(s)"
    )
    print(f"  structure: {result.structure}")
    if result.certificate is not None:
        print(
            f"  certificate ok: {result.certificate.ok}, worst sign violation "
            f"{result.certificate.worst_violation:.1e}, max |H| "
            f"{result.certificate.hamiltonian_deviation:.1e}"
        )
    if html is not None:
        times = np.linspace(0.0, result.final_time, 61)
        states = lagbang.sample_states(robot, x0, result.schedule, times)
        configurations = np.array([robot.configuration(x[:6]) for x in states])
        write_html(html, robot.model, robot.visual_model, times, configurations)
        print(f"  wrote {html}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--html", help="write the UR5 motion as an offline playback page")
    args = parser.parse_args()
    chatter_and_optimum()
    ur5_motion(args.html)
