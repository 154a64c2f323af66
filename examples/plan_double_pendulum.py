"""Plan the thesis's Ex. 5.4 motion on our URDF arm and print the torque schedule.

Run from the repository root::

    python examples/plan_double_pendulum.py
"""

import numpy as np

import lagbang

if __name__ == "__main__":
    robot = lagbang.Robot.from_urdf("robots/double_pendulum.urdf")
    plan = lagbang.plan(robot, start=[0.0, 0.0], goal=[-np.pi / 3, 2 * np.pi / 3])
    print(f"final time: {plan.final_time:.6f} s ({plan.status})")
    for joint, times in plan.switch_times.items():
        print(f"  {joint}: starts at {plan.initial_torque[joint]:+.0f} N·m, switches at {times}")
    print(plan.certificate.message)
