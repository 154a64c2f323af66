"""The thesis's figures: iteration histories, trajectories, switching functions, plan figure."""

from __future__ import annotations

import subprocess
import sys
import types

import numpy as np
import pytest

from lagbang import InvalidInputError, Schedule, sample_states, solve_switching_times, thesis
from lagbang.plans.plots import (
    plot_plan,
    plot_switching_functions,
    plot_switching_history,
    plot_trajectories,
    save_figure,
    switching_time_labels,
)
from tests.plans import solved_plan

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def r_theta_run():
    example = thesis.example("5.2")
    system = example.system()
    result = solve_switching_times(system, example.x0, example.target, example.guess)
    return system, example, result


def test_importing_lagbang_does_not_import_matplotlib():
    code = "import sys, lagbang, lagbang.plans.plots; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_switching_time_labels_name_control_and_switch():
    schedule = Schedule([1, -1], [[0.1, 0.2], [0.3]], 1.0)
    assert switching_time_labels(schedule) == ["$t_{1,1}$", "$t_{1,2}$", "$t_{2,1}$", "$t_f$"]


def test_switching_history_has_one_line_per_entry(r_theta_run, tmp_path):
    _, example, result = r_theta_run
    figure = plot_switching_history(result.history, example.guess, title="Fig. 5.6")
    (axes,) = figure.axes
    assert len(axes.lines) == example.guess.to_vector().size
    np.testing.assert_array_equal(axes.lines[-1].get_ydata(), [T[-1] for T in result.history])
    save_figure(figure, tmp_path / "history.png")
    assert (tmp_path / "history.png").read_bytes()[:8] == PNG


def test_switching_history_rejects_mismatched_labels(r_theta_run):
    _, _, result = r_theta_run
    with pytest.raises(InvalidInputError, match="pass the schedule that was optimised"):
        plot_switching_history(result.history, Schedule([1], [[0.5]], 1.0))
    with pytest.raises(InvalidInputError, match="history"):
        plot_switching_history([])


def test_trajectories_mark_every_switch(r_theta_run, tmp_path):
    system, example, result = r_theta_run
    schedule = result.schedule
    times = np.linspace(0.0, schedule.final_time, 200)
    states = sample_states(system, example.x0, schedule, times)
    controls = schedule.controls(times, system.lower, system.upper)
    figure = plot_trajectories(times, states, controls, schedule.switch_times, title="Fig. 5.7")
    top, bottom = figure.axes
    assert len(bottom.lines) == 2 + sum(schedule.switch_counts)  # steps + dotted switch lines
    assert len(top.lines) == 4 + sum(schedule.switch_counts)
    save_figure(figure, tmp_path / "trajectories.svg")
    assert (tmp_path / "trajectories.svg").read_text().lstrip().startswith("<?xml")


def test_switching_functions_are_drawn_with_the_controls():
    schedule = Schedule([1], [[1.0]], 2.0)
    times = np.linspace(0.0, 2.0, 50)
    certificate = types.SimpleNamespace(times=times, switching_functions=(times - 1.0)[:, None])
    figure = plot_switching_functions(certificate, schedule, [-1.0], [1.0])
    top, _ = figure.axes
    np.testing.assert_array_equal(top.lines[0].get_ydata(), times - 1.0)


def test_plan_figure_has_states_torques_and_switching_functions(tmp_path):
    made = solved_plan()
    assert len(plot_plan(made).axes) == 3  # the test certificate has no samples
    times = np.linspace(0.0, made.final_time, 20)
    sampled = types.SimpleNamespace(
        ok=True, times=times, switching_functions=np.zeros((20, 2)), worst_violation=0.0
    )
    object.__setattr__(made, "certificate", sampled)
    figure = plot_plan(made)
    assert [ax.get_ylabel() for ax in figure.axes] == [
        "position",
        "velocity",
        "torque [N·m]",
        "switching function",
    ]
    save_figure(figure, tmp_path / "plan.png")
    assert (tmp_path / "plan.png").read_bytes()[:8] == PNG


def test_save_figure_needs_a_known_suffix(tmp_path):
    figure = plot_plan(solved_plan())
    with pytest.raises(InvalidInputError, match="has no suffix"):
        save_figure(figure, tmp_path / "plan")
    with pytest.raises(InvalidInputError, match="cannot write 'xyz'"):
        save_figure(figure, tmp_path / "plan.xyz")
    assert list(tmp_path.iterdir()) == []
