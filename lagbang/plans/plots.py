"""The thesis's figures, drawn with matplotlib.

* :func:`plot_switching_history`: the switching-time vector T (eq. 3.1) at each
  iteration (Figs. 2.2, 2.3, 3.4, 3.5, 5.1, 5.3, 5.6, 5.8, 5.11, 5.15, 5.17);
* :func:`plot_trajectories`: states and bang-bang controls with the switches
  marked (Figs. 2.4, 5.2, 5.4, 5.7, 5.9, 5.10, 5.12, 5.13, 5.16, 5.18);
* :func:`plot_switching_functions`: a certificate's switching functions with
  the controls they select;
* :func:`plot_plan`: all three panels of a :class:`~lagbang.Plan` in one
  figure, which :func:`save_figure` writes atomically.

Figures are built with :class:`matplotlib.figure.Figure` directly (no pyplot,
no global backend state, headless-safe); matplotlib is imported only when a
function is called, so ``import lagbang`` stays light.
"""

from __future__ import annotations

import io
import os
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from .._files import atomic_write
from ..exceptions import InvalidInputError
from ..schedule import Schedule
from .limits import joint_units

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from .motion import Plan


def _figure(rows: int, width: float = 7.0, height: float = 2.4) -> tuple[Figure, list[Axes]]:
    from matplotlib.figure import Figure

    figure = Figure(figsize=(width, height * rows), layout="constrained")
    axes = figure.subplots(rows, 1, sharex=True, squeeze=False)[:, 0]
    return figure, list(axes)


def switching_time_labels(schedule: Schedule) -> list[str]:
    """Labels of the T vector's entries: ``t1,1 ... tm,ns`` (control, switch) then ``tf``."""
    labels = [
        f"$t_{{{j + 1},{i + 1}}}$"
        for j, count in enumerate(schedule.switch_counts)
        for i in range(count)
    ]
    return [*labels, "$t_f$"]


def plot_switching_history(
    history: Sequence[ArrayLike], schedule: Schedule | None = None, title: str = ""
) -> Figure:
    """The switching-time vector at each iteration (Figs. 2.2-5.17).

    Parameters
    ----------
    history
        T vectors (eq. 3.1), e.g. :attr:`SwitchingTimeResult.history`: the start
        and one per iteration, each of shape (p,) [s].
    schedule
        Any schedule with the same switch counts, for the entry labels; default
        ``T1 ... Tp``.
    title
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    T = np.array([np.asarray(row, dtype=float) for row in history])
    if T.ndim != 2 or T.shape[0] == 0:
        raise InvalidInputError(
            "history", f"expected a non-empty list of equal-length T vectors, got shape {T.shape}"
        )
    labels = (
        [f"$T_{{{i + 1}}}$" for i in range(T.shape[1])]
        if schedule is None
        else switching_time_labels(schedule)
    )
    if len(labels) != T.shape[1]:
        raise InvalidInputError(
            "schedule",
            f"has {len(labels)} T entries but the history has {T.shape[1]}; pass the "
            "schedule that was optimised",
        )
    figure, (axes,) = _figure(1, height=3.6)
    iterations = np.arange(T.shape[0])
    for i, label in enumerate(labels):
        style = "--" if i == len(labels) - 1 else "-"  # t_f dashed
        axes.plot(iterations, T[:, i], marker=".", linestyle=style, label=label)
    axes.set_xlabel("iteration")
    axes.set_ylabel("switching time [s]")
    axes.legend(loc="best", ncol=max(1, len(labels) // 6), fontsize="small")
    axes.grid(alpha=0.3)
    if title:
        axes.set_title(title)
    return figure


def _mark_switches(axes: Sequence[Axes], switch_times: Sequence[ArrayLike]) -> None:
    colors = [f"C{j}" for j in range(len(switch_times))]
    for ax in axes:
        for color, times in zip(colors, switch_times):
            for t in np.atleast_1d(np.asarray(times, dtype=float)):
                ax.axvline(t, color=color, linestyle=":", linewidth=0.9)


def _draw_controls(
    ax: Axes, times: ArrayLike, controls: ArrayLike, names: Sequence[str], unit: str
) -> None:
    t = np.asarray(times, dtype=float)
    u = np.asarray(controls, dtype=float).reshape(t.size, -1)
    for j in range(u.shape[1]):
        ax.step(t, u[:, j], where="post", color=f"C{j}", label=names[j])
    ax.set_ylabel(f"torque {unit}" if unit else "control")
    ax.legend(loc="best", fontsize="small")
    ax.grid(alpha=0.3)


def plot_trajectories(
    times: ArrayLike,
    states: ArrayLike,
    controls: ArrayLike,
    switch_times: Sequence[ArrayLike] = (),
    state_names: Sequence[str] | None = None,
    control_names: Sequence[str] | None = None,
    title: str = "",
) -> Figure:
    """State and control trajectories with the switches marked (Figs. 2.4, 5.2, ...).

    Parameters
    ----------
    times : array_like, shape (N,)
        Sample times [s].
    states : array_like, shape (N, n)
        States at ``times``.
    controls : array_like, shape (N, m)
        Controls applied from each sample on (drawn as steps).
    switch_times
        Switch instants [s] of each control, drawn as dotted lines in its color.
    state_names, control_names
        Legend labels; default ``x1..xn``, ``u1..um``.
    title
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
        Two panels: states, then controls.
    """
    t = np.asarray(times, dtype=float)
    x = np.asarray(states, dtype=float).reshape(t.size, -1)
    u = np.asarray(controls, dtype=float).reshape(t.size, -1)
    xs = state_names or [f"$x_{{{i + 1}}}$" for i in range(x.shape[1])]
    us = control_names or [f"$u_{{{j + 1}}}$" for j in range(u.shape[1])]
    figure, (top, bottom) = _figure(2)
    for i in range(x.shape[1]):
        top.plot(t, x[:, i], label=xs[i])
    top.set_ylabel("state")
    top.legend(loc="best", fontsize="small")
    top.grid(alpha=0.3)
    _draw_controls(bottom, t, u, us, "")
    bottom.set_xlabel("time [s]")
    _mark_switches([top, bottom], switch_times)
    if title:
        figure.suptitle(title)
    return figure


def _draw_switching_functions(
    ax: Axes, times: ArrayLike, values: ArrayLike, names: Sequence[str]
) -> None:
    t = np.asarray(times, dtype=float)
    phi = np.asarray(values, dtype=float).reshape(t.size, -1)
    for j in range(phi.shape[1]):
        ax.plot(t, phi[:, j], color=f"C{j}", label=names[j])
    ax.axhline(0.0, color="k", linewidth=0.6)
    ax.set_ylabel("switching function")
    ax.legend(loc="best", fontsize="small")
    ax.grid(alpha=0.3)


def plot_switching_functions(
    certificate: Any,
    schedule: Schedule,
    lower: ArrayLike,
    upper: ArrayLike,
    control_names: Sequence[str] | None = None,
) -> Figure:
    """A certificate's switching functions above the bang-bang controls they select.

    Parameters
    ----------
    certificate
        A :class:`lagbang.certificate.Certificate`: ``times`` (N,) [s] and
        ``switching_functions`` (N, m).
    schedule
        The schedule certified.
    lower, upper : array_like, shape (m,)
        Control bounds.
    control_names
        Legend labels; default ``u1..um``.

    Returns
    -------
    matplotlib.figure.Figure
        Switching functions (zero crossings should sit on the dotted switch
        lines), then the controls.
    """
    t = np.asarray(certificate.times, dtype=float)
    m = schedule.n_controls
    names = control_names or [f"$u_{{{j + 1}}}$" for j in range(m)]
    figure, (top, bottom) = _figure(2)
    _draw_switching_functions(top, t, certificate.switching_functions, names)
    _draw_controls(bottom, t, schedule.controls(t, lower, upper), names, "")
    bottom.set_xlabel("time [s]")
    _mark_switches([top, bottom], schedule.switch_times)
    return figure


def plot_plan(plan: Plan, samples: int = 400) -> Figure:
    """Positions, velocities, torques and (if available) switching functions of a plan.

    Parameters
    ----------
    plan
        The plan.
    samples
        Number of sample times on :math:`[0, t_f]` (switch instants are added).

    Returns
    -------
    matplotlib.figure.Figure
    """
    robot = plan.robot
    schedule = plan.schedule
    times = np.union1d(
        np.linspace(0.0, plan.final_time, samples), np.concatenate([[0.0], *schedule.switch_times])
    )
    states = plan.state(times)
    n = robot.n_joints
    certificate = plan.certificate
    has_phi = hasattr(certificate, "switching_functions") and hasattr(certificate, "times")
    figure, axes = _figure(4 if has_phi else 3)
    units = joint_units(robot)
    for i, name in enumerate(robot.joint_names):
        axes[0].plot(times, states[:, i], label=f"{name} [{units[i]}]")
        axes[1].plot(times, states[:, n + i], label=f"{name} [{units[i]}/s]")
    if plan.velocity_bounds is not None:  # the speed limits the plan holds
        for limit in plan.velocity_bounds.limits:
            for side in (-1.0, 1.0):
                axes[1].axhline(side * limit, color="0.4", linestyle="--", linewidth=0.8)
    for ax, what in zip(axes[:2], ("position", "velocity")):
        ax.set_ylabel(what)
        ax.legend(loc="best", fontsize="small")
        ax.grid(alpha=0.3)
    names = robot.actuated_joint_names
    actuated_units = {units[robot.joint_names.index(name)] for name in names}
    torque_unit = (
        "[" + ", ".join(sorted({"rad": "N·m", "m": "N"}[u] for u in actuated_units)) + "]"
    )
    columns = [robot.joint_names.index(name) for name in names]
    controls = plan.torque(times)[:, columns]
    _draw_controls(axes[2], times, controls, names, torque_unit)
    if has_phi:
        _draw_switching_functions(
            axes[3], certificate.times, certificate.switching_functions, names
        )
    axes[-1].set_xlabel("time [s]")
    _mark_switches(axes, schedule.switch_times)
    verdict = "none" if certificate is None else ("ok" if certificate.ok else "failed")
    figure.suptitle(
        f"{robot.name}: $t_f$ = {plan.final_time:.6g} s ({plan.status}; certificate {verdict})"
    )
    return figure


def save_figure(figure: Figure, path: str | os.PathLike[str], dpi: int = 120) -> None:
    """Write ``figure`` to ``path`` (format from the suffix, e.g. ``.png``), atomically."""
    suffix = os.fspath(path).rsplit(".", 1)[-1].lower() if "." in os.fspath(path) else ""
    if not suffix:
        raise InvalidInputError(
            "path", f"{path} has no suffix; name the file e.g. plan.png, plan.pdf or plan.svg"
        )
    buffer = io.BytesIO()
    try:
        figure.savefig(buffer, format=suffix, dpi=dpi)
    except ValueError as exc:
        raise InvalidInputError(
            "path", f"matplotlib cannot write {suffix!r} files ({exc}); use .png, .pdf or .svg"
        ) from exc
    with atomic_write(path, binary=True) as stream:
        stream.write(buffer.getvalue())
