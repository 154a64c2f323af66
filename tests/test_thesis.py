"""The thesis's robots through our URDFs give the same schedules as its equations."""

import numpy as np
import pytest

from lagbang import solve_switching_times, thesis
from tests.resimulate import resimulate


@pytest.mark.parametrize("key", ["5.2", "5.4a-1", "5.4a-2", "5.4b"])
def test_urdf_and_thesis_equations_give_the_same_schedule(key):
    equations, urdf = thesis.example(key), thesis.example(key + "-urdf")
    by_equations = solve_switching_times(
        equations.system(), equations.x0, equations.target, equations.guess
    )
    robot = urdf.system()
    by_urdf = solve_switching_times(robot, urdf.x0, urdf.target, urdf.guess)
    assert by_urdf.status == by_equations.status
    np.testing.assert_allclose(
        urdf.to_thesis_order(by_urdf.schedule).to_vector(),
        by_equations.schedule.to_vector(),
        atol=1e-6,
    )
    if by_urdf.success:
        np.testing.assert_allclose(
            resimulate(robot, urdf.x0, by_urdf.schedule), urdf.target, atol=1e-7
        )


def test_ex_5_2_through_the_urdf_reaches_the_thesis_final_time_from_near_it():
    urdf = thesis.example("5.2-urdf")
    near = urdf.guess.with_vector(
        # torque switches (u2), then force switches (u1), then t_f: thesis order swapped
        [0.34, 0.34, 0.98, 0.0, 0.87, 1.10, 1.96]
    )
    result = solve_switching_times(urdf.system(), urdf.x0, urdf.target, near)
    assert result.success
    assert result.schedule.final_time == pytest.approx(1.9644, abs=1e-3)


def test_example_lookup_lists_valid_keys():
    with pytest.raises(KeyError, match="valid keys"):
        thesis.example("9.9")
