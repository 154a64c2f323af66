r"""Fixed-base robot manipulators from a URDF, with dynamics from Pinocchio.

The state is :math:`X = [Q; \dot Q]` (eq. 4.2) with one coordinate per degree of
freedom, and the equations of motion :math:`M(Q) \ddot Q + h(Q, \dot Q) = S U`
are put in the control-affine form of eq. (4.8):

.. math::

    \dot X = \begin{bmatrix} \dot Q \\ M^{-1}(S U - h) \end{bmatrix},\qquad
    \frac{\partial \dot X}{\partial X} =
    \begin{bmatrix} 0 & I \\ \partial \ddot Q/\partial Q &
    \partial \ddot Q/\partial \dot Q \end{bmatrix},\qquad
    F(X) = \begin{bmatrix} 0 \\ M^{-1} S \end{bmatrix}.

Accelerations come from Pinocchio's articulated-body algorithm and the state
Jacobian from its analytic ABA derivatives (Carpentier & Mansard, 2018), which
replace the user-supplied :math:`\partial D/\partial q_i` and
:math:`\partial^2 D/\partial q_i \partial q_j` of eqs. (4.12)-(4.21).

Joint ordering: states, joint names and limits follow Pinocchio's joint order
(depth-first from the root, as in the URDF tree). Continuous joints are stored
in Pinocchio as :math:`(\cos\theta, \sin\theta)`; in the state they are the
angle :math:`\theta` relative to :func:`pinocchio.neutral`.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from .._compiled import CompiledArcs
from .._validation import as_vector
from ..exceptions import InvalidInputError, RobotModelError
from ..system import ControlAffineSystem, Matrix, Vector
from ._arc_flow import arc_flow
from .files import EXAMPLE_ROBOTS, example_robot_data_share, load_urdf
from .joints import (
    actuated_indices,
    check_inertias,
    check_joints,
    gravity_vector,
    joint_limits,
    torque_bounds,
)


class Robot(CompiledArcs, ControlAffineSystem):
    r"""A fixed-base manipulator :math:`M \ddot q + h = S u` as :math:`\dot X = G + F U` (eq. 4.8).

    Build it with :meth:`from_urdf` or :meth:`from_example_robot_data`; the
    constructor takes a Pinocchio model directly. The model is copied: neither
    the caller's model nor the robot's changes afterwards. One
    :class:`pinocchio.Data` is reused by every evaluation, so a robot must not
    be shared between threads.

    Parameters
    ----------
    model
        Pinocchio model of revolute, continuous and prismatic joints (one
        degree of freedom each). Not modified.
    visual_model
        Visual geometry for playback; kept as given, or None.
    gravity
        None keeps ``model.gravity``; a number ``g >= 0`` [m/s²] gives
        ``(0, 0, -g)``; a 3-vector [m/s²] is used as is.
    actuated
        Names of the driven joints, in control order; the others get zero
        torque. Default: every joint, in joint order.
    torque_limits
        Control bounds [N·m for revolute, N for prismatic joints]. None uses the
        URDF effort limits ``±model.effortLimit``; a number or one number per
        actuated joint gives symmetric bounds; an array of shape ``(2, m)`` is
        ``(lower, upper)``.
    name, urdf_path
        Labels; default ``model.name`` and None.

    Attributes
    ----------
    lower, upper : ndarray, shape (m,)
        Torque bounds [N·m or N], in the order of :attr:`actuated_joint_names`.
    position_lower, position_upper : ndarray, shape (nv,)
        Joint limits in state coordinates [rad or m]; ±inf for continuous
        joints and for joints whose URDF limits are empty (lower >= upper).
    velocity_limit : ndarray, shape (nv,)
        [rad/s or m/s]; inf where the URDF gives none (0, inf or NaN).
    joint_names, actuated_joint_names : list of str
        All joints (state order) and the driven ones (control order).
    """

    def __init__(
        self,
        model: pin.Model,
        visual_model: pin.GeometryModel | None = None,
        *,
        gravity: float | ArrayLike | None = None,
        actuated: Sequence[str] | str | None = None,
        torque_limits: float | ArrayLike | None = None,
        name: str | None = None,
        urdf_path: str | Path | None = None,
    ) -> None:
        if not isinstance(model, pin.Model):
            raise InvalidInputError(
                "model",
                f"must be a pinocchio.Model, got {type(model).__name__}; load a URDF with "
                "Robot.from_urdf",
            )
        self._model = model.copy()
        self._model.gravity.linear = gravity_vector(gravity, np.array(model.gravity.linear))
        self._data = self._model.createData()
        self.visual_model = visual_model
        self.name = model.name if name is None else name
        self.urdf_path = None if urdf_path is None else Path(urdf_path)
        self.joint_names = check_joints(self._model, self.name)
        check_inertias(self._model)
        self._flow = arc_flow(self._model)  # the compiled arcs (CompiledArcs)
        n = self._nv = self._model.nv
        self._neutral = pin.neutral(self._model)
        self._continuous = self._model.nq != n
        act = actuated_indices(actuated, self.joint_names)
        self.actuated_joint_names = [self.joint_names[i] for i in act]
        self._actuated = np.array(act, dtype=int)
        self._fully_actuated = act == list(range(n))
        self._jacobian_template = np.zeros((2 * n, 2 * n))
        self._jacobian_template[:n, n:] = np.eye(n)
        lower, upper = torque_bounds(
            torque_limits, np.array(self._model.effortLimit)[act], self.actuated_joint_names
        )
        self.position_lower, self.position_upper, self.velocity_limit = joint_limits(self._model)
        super().__init__(
            drift=self.drift,
            input_matrix=self.input_matrix,
            lower=lower,
            upper=upper,
            drift_jacobian=self.drift_jacobian,
            input_jacobian=self.input_jacobian,
            state_names=[f"{s}_{j}" for s in ("q", "v") for j in self.joint_names],
            control_names=[f"tau_{j}" for j in self.actuated_joint_names],
            state_dimension=2 * n,
        )

    # -- construction ------------------------------------------------------
    @classmethod
    def from_urdf(
        cls,
        path: str | Path,
        gravity: float | ArrayLike | None = None,
        actuated: Sequence[str] | str | None = None,
        torque_limits: float | ArrayLike | None = None,
        package_dirs: Sequence[str | Path] | None = None,
    ) -> Robot:
        """Load a fixed-base robot from a URDF file.

        Parameters
        ----------
        path
            The ``.urdf`` file.
        gravity, actuated, torque_limits
            As for :class:`Robot`.
        package_dirs
            Folders in which ``package://<pkg>/...`` mesh paths are looked up
            (each must contain ``<pkg>/``). Default: the URDF's folder and its
            three parents. If meshes cannot be found, :attr:`visual_model` is
            None and a warning is logged.

        Raises
        ------
        RobotModelError
            Missing file, malformed XML, unsupported joints, missing effort limits.
        """
        if not isinstance(path, str | os.PathLike):
            raise InvalidInputError("path", f"must be the path of a .urdf file, got {path!r}")
        path = Path(path).expanduser().resolve()
        if package_dirs is None:
            package_dirs = [path.parent, *list(path.parents)[1:4]]
        elif (
            isinstance(package_dirs, str)
            or not isinstance(package_dirs, Sequence)
            or not all(isinstance(folder, str | os.PathLike) for folder in package_dirs)
        ):
            raise InvalidInputError(
                "package_dirs", f"must be a sequence of folders, got {package_dirs!r}"
            )
        model, visual = load_urdf(path, package_dirs)
        return cls(
            model,
            visual,
            gravity=gravity,
            actuated=actuated,
            torque_limits=torque_limits,
            urdf_path=path,
        )

    @classmethod
    def from_example_robot_data(
        cls,
        name: str,
        gravity: float | ArrayLike | None = None,
        actuated: Sequence[str] | str | None = None,
        torque_limits: float | ArrayLike | None = None,
    ) -> Robot:
        """Load one of :data:`EXAMPLE_ROBOTS` from the installed example-robot-data.

        Raises
        ------
        RobotModelError
            If ``name`` is not in :data:`EXAMPLE_ROBOTS` (the message lists them).
        """
        if not isinstance(name, str) or name not in EXAMPLE_ROBOTS:
            raise RobotModelError(
                f"unknown example robot {name!r}; choose one of {sorted(EXAMPLE_ROBOTS)}"
            )
        entry = EXAMPLE_ROBOTS[name]
        share = example_robot_data_share()
        path = share / "example-robot-data" / "robots" / entry.urdf
        model, visual = load_urdf(path, [share], entry.locked_joints)
        return cls(
            model,
            visual,
            gravity=gravity,
            actuated=actuated,
            torque_limits=torque_limits,
            name=name,
            urdf_path=path,
        )

    # -- coordinates -------------------------------------------------------
    @property
    def model(self) -> pin.Model:
        """A copy of the Pinocchio model, with this robot's gravity; editing it changes nothing."""
        return self._model.copy()

    @property
    def n_joints(self) -> int:
        """Number of degrees of freedom ``nv``; the state has ``2 nv`` entries."""
        return self._nv

    def configuration(self, q_state: ArrayLike) -> Vector:
        """Pinocchio configuration, shape (model.nq,), of joint coordinates ``q_state`` (nv,)."""
        return self._configuration(as_vector(q_state, "q_state", self._nv)).copy()

    def state_from_configuration(self, q_pin: ArrayLike) -> Vector:
        """Joint coordinates, shape (nv,) [rad or m], of a Pinocchio configuration (model.nq,)."""
        q = as_vector(q_pin, "q_pin", self._model.nq)
        return pin.difference(self._model, self._neutral, q) if self._continuous else q

    def _configuration(self, q: Vector) -> Vector:
        return pin.integrate(self._model, self._neutral, q) if self._continuous else q

    def _torque(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        """Joint torques ``S u``: shape (nv,) for ``u`` of shape (m,), (K, nv) for (K, m)."""
        u = np.asarray(u, dtype=float)
        if self._fully_actuated:
            return u
        tau = np.zeros(u.shape[:-1] + (self._nv,))
        tau[..., self._actuated] = u
        return tau

    _compiled_controls = _torque  # the compiled arcs (CompiledArcs) take joint torques

    def _compiled_input_matrices(self, F: NDArray[np.float64]) -> NDArray[np.float64]:
        """``F S``: the actuated joints' columns of the torque input matrices (K, 2 nv, nv)."""
        return F if self._fully_actuated else F[:, :, self._actuated]

    # -- model functions (eq. 4.8) -------------------------------------------
    def dynamics(self, x: Vector, u: Vector) -> Vector:
        r""":math:`\dot X = [\dot q;\ \mathrm{aba}(q, \dot q, S u)]`, shape (2 nv,)."""
        n = self._nv
        ddq = pin.aba(self._model, self._data, self._configuration(x[:n]), x[n:], self._torque(u))
        return np.concatenate((x[n:], ddq))

    def drift(self, x: Vector) -> Vector:
        r""":math:`G(X) = [\dot q;\ -M^{-1} h]` (eq. 4.6), shape (2 nv,)."""
        return self.dynamics(x, np.zeros(self.n_controls))

    def input_matrix(self, x: Vector) -> Matrix:
        r""":math:`F(X) = [0;\ M^{-1} S]` (eq. 4.7), shape (2 nv, m)."""
        return self.input_matrices(np.asarray(x, dtype=float)[None, :])[0]

    def time_scale(self, x0: Vector, target: Vector) -> float | None:
        r"""Double-integrator estimate of the move's duration [s], for the structure search.

        Each joint is taken alone as a double integrator with the acceleration
        its own torque's full range gives it at ``x0``'s configuration,
        :math:`a_j = |(M^{-1})_{jj}| (u^+_j - u^-_j)/2` (an unactuated joint:
        the sum over every actuated torque; gravity and the other torques
        ignored), moving rest to rest over :math:`|\Delta q_j|` in
        :math:`2 \sqrt{|\Delta q_j| / a_j}`, plus :math:`|\Delta v_j| / a_j` for
        the change of velocity; the slowest joint sets the scale (why these
        choices: ``docs/tuning.md``, ``HORIZON_FACTORS``).

        Returns
        -------
        float or None
            None when no joint has to move, or none has a finite acceleration
            (a singular mass matrix at ``x0``).
        """
        n = self._nv
        coupling = np.abs(self.input_matrix(x0)[n:]) * (0.5 * (self.upper - self.lower))
        acceleration = coupling.sum(axis=1)  # an unactuated joint: from every torque
        acceleration[self._actuated] = coupling[self._actuated, np.arange(self.n_controls)]
        dq, dv = np.abs(target[:n] - x0[:n]), np.abs(target[n:] - x0[n:])
        with np.errstate(invalid="ignore"):  # a singular mass matrix gives inf and nan
            moving = (dq + dv > 0.0) & np.isfinite(acceleration) & (acceleration > 0.0)
        if not np.any(moving):
            return None
        a = acceleration[moving]
        return float(np.max(2.0 * np.sqrt(dq[moving] / a) + dv[moving] / a))

    def holds_velocities(self, controls: NDArray[np.int64], states: NDArray[np.int64]) -> bool:
        """Whether ``states`` are the velocities of the joints that ``controls`` drive.

        The compiled arcs then hold them: a NaN torque in :meth:`propagate`'s control
        keeps that joint's velocity (its acceleration zero), the torque solving the
        partitioned dynamics (``src/flow.cpp``, ``held_rhs``).
        """
        return bool(np.array_equal(np.asarray(states), self._nv + self._actuated[controls]))

    def dynamics_and_jacobian(self, x: Vector, u: Vector) -> tuple[Vector, Matrix]:
        r""":math:`\dot X` and :math:`\partial \dot X/\partial X` from one ABA-derivatives call.

        Returns
        -------
        xdot : ndarray, shape (2 nv,)
        jacobian : ndarray, shape (2 nv, 2 nv)
            ``[[0, I], [d qdd/dq, d qdd/dv]]``.
        """
        n = self._nv
        ddq_dq, ddq_dv, _ = pin.computeABADerivatives(
            self._model, self._data, self._configuration(x[:n]), x[n:], self._torque(u)
        )
        jacobian = self._jacobian_template.copy()
        jacobian[n:, :n] = ddq_dq
        jacobian[n:, n:] = ddq_dv
        return np.concatenate((x[n:], self._data.ddq)), jacobian

    def state_jacobian(self, x: Vector, u: Vector) -> Matrix:
        r""":math:`\partial \dot X/\partial X`, shape (2 nv, 2 nv), analytic."""
        return self.dynamics_and_jacobian(x, u)[1]

    def drift_jacobian(self, x: Vector) -> Matrix:
        r""":math:`\partial G/\partial X`, shape (2 nv, 2 nv), analytic."""
        return self.state_jacobian(x, np.zeros(self.n_controls))

    def input_jacobian(self, x: Vector) -> Matrix:
        r""":math:`\partial F/\partial X`, shape (2 nv, m, 2 nv), analytic.

        :math:`\ddot q` is affine in the torque, so column ``j`` is the state
        Jacobian at ``u = e_j`` minus the one at ``u = 0``.
        """
        m = self.n_controls
        base = self.drift_jacobian(x)
        columns = [self.state_jacobian(x, np.eye(m)[j]) - base for j in range(m)]
        return np.stack(columns, axis=1)
