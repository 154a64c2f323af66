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

import importlib.metadata
import logging
import os
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ._arc_flow import arc_flow
from ._compiled import CompiledArcs
from ._flow import JOINT_KINDS
from ._urdf_checks import check_urdf_elements
from ._validation import as_array, as_vector, check_bounds
from .exceptions import InvalidInputError, RobotModelError
from .system import ControlAffineSystem, Matrix, Vector

logger = logging.getLogger(__name__)

#: Pinocchio joint models with one degree of freedom that :class:`Robot` accepts, by family:
#: those the compiled arcs build (``src/flow.cpp``'s table).
_REVOLUTE, _PRISMATIC, _CONTINUOUS = (
    {kind for kind, (family, _) in JOINT_KINDS.items() if family == name}
    for name in ("revolute", "prismatic", "continuous")
)
_UNSUPPORTED_KINDS = {
    "JointModelFreeFlyer": "a floating base (free-flyer)",
    "JointModelSpherical": "a spherical",
    "JointModelSphericalZYX": "a spherical",
    "JointModelPlanar": "a planar",
    "JointModelTranslation": "a translation",
}


@dataclass(frozen=True)
class _ExampleRobot:
    """Where an example-robot-data robot lives and how it is prepared."""

    urdf: str  # relative to share/example-robot-data/robots
    locked_joints: tuple[str, ...] = ()  # locked at pinocchio.neutral


#: Fixed-base robots of example-robot-data 6 that :meth:`Robot.from_example_robot_data`
#: loads. Panda's two finger joints are locked closed (0 m) with
#: :func:`pinocchio.buildReducedModel`: they are a gripper, not part of the arm
#: motion, and left free they would need torques of their own; locked, their mass
#: rides on the hand. The double pendulums ship ``effort="0"``: pass ``torque_limits``.
EXAMPLE_ROBOTS: dict[str, _ExampleRobot] = {
    "double_pendulum": _ExampleRobot("double_pendulum_description/urdf/double_pendulum.urdf"),
    "double_pendulum_continuous": _ExampleRobot(
        "double_pendulum_description/urdf/double_pendulum_continuous.urdf"
    ),
    "double_pendulum_simple": _ExampleRobot(
        "double_pendulum_description/urdf/double_pendulum_simple.urdf"
    ),
    "panda": _ExampleRobot(
        "panda_description/urdf/panda.urdf",
        locked_joints=("panda_finger_joint1", "panda_finger_joint2"),
    ),
    "ur3": _ExampleRobot("ur_description/urdf/ur3_robot.urdf"),
    "ur5": _ExampleRobot("ur_description/urdf/ur5_robot.urdf"),
    "ur10": _ExampleRobot("ur_description/urdf/ur10_robot.urdf"),
}


def example_robot_data_share() -> Path:
    """The ``share`` folder of the installed example-robot-data (holds ``example-robot-data/``).

    Raises
    ------
    RobotModelError
        If example-robot-data is not installed or has no robots folder.
    """
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as exc:
        raise RobotModelError(
            "example-robot-data is not installed: install it by `pip install example-robot-data`"
        ) from exc
    share = Path(str(dist.locate_file("cmeel.prefix/share")))
    if not (share / "example-robot-data" / "robots").is_dir():
        raise RobotModelError(
            f"example-robot-data has no robots folder under {share}; reinstall it by "
            "`pip install --force-reinstall example-robot-data`"
        )
    return share


def _check_urdf_file(path: Path, locked_joints: Sequence[str] = ()) -> None:
    """Fail with a clear message before Pinocchio sees a missing or malformed file, or
    one that describes no physical robot (``locked_joints`` may mimic others)."""
    if not path.is_file():
        raise RobotModelError(f"URDF file {path} does not exist; pass the path of a .urdf file")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise RobotModelError(
            f"URDF file {path} is not well-formed XML ({exc}); fix the XML syntax"
        ) from exc
    if root.tag != "robot":
        raise RobotModelError(
            f"URDF file {path} has root element <{root.tag}>; a URDF's root must be <robot>"
        )
    check_urdf_elements(root, path, locked_joints)


def _load_urdf(
    path: Path, package_dirs: Sequence[str | Path], locked_joints: Sequence[str] = ()
) -> tuple[pin.Model, pin.GeometryModel | None]:
    """Build the kinematic model and, if its meshes resolve, the visual geometry."""
    _check_urdf_file(path, locked_joints)
    try:
        model = pin.buildModelFromUrdf(str(path))
    except (ValueError, RuntimeError) as exc:
        raise RobotModelError(f"Pinocchio cannot read {path}: {exc}; fix the URDF") from exc
    dirs = [str(d) for d in package_dirs]
    try:
        visual = pin.buildGeomFromUrdf(
            model, str(path), pin.GeometryType.VISUAL, package_dirs=dirs
        )
    except (ValueError, RuntimeError) as exc:
        logger.warning("no visual model for %s (%s); pass package_dirs to find meshes", path, exc)
        visual = None
    if locked_joints:
        ids = [model.getJointId(name) for name in locked_joints]
        q0 = pin.neutral(model)
        if visual is None:
            model = pin.buildReducedModel(model, ids, q0)
        else:
            model, (visual,) = pin.buildReducedModel(model, [visual], ids, q0)
    return model, visual


def _gravity_vector(gravity: float | ArrayLike | None, default: Vector) -> Vector:
    """Gravity [m/s²], shape (3,): None keeps ``default``, a number g gives (0, 0, -g)."""
    if gravity is None:
        return default
    values = as_array(gravity, "gravity")
    if values.ndim == 0:
        g = float(values)
        if not np.isfinite(g) or g < 0.0:
            raise InvalidInputError(
                "gravity",
                f"a number sets the magnitude along -z and must be >= 0, got {g}; "
                "pass a 3-vector such as (0, 0, 9.81) for other directions",
            )
        return np.array([0.0, 0.0, -g])
    return as_vector(values, "gravity", 3)


def _torque_bounds(
    torque_limits: float | ArrayLike | None, effort: Vector, names: Sequence[str]
) -> tuple[Vector, Vector]:
    """Lower and upper torque bounds [N·m or N] of the actuated joints, shape (m,) each."""
    m = len(names)
    if torque_limits is None:
        unusable = [i for i in range(m) if not (np.isfinite(effort[i]) and effort[i] > 0.0)]
        if unusable:
            listing = ", ".join(f"{names[i]!r} (effort={effort[i]})" for i in unusable)
            raise RobotModelError(
                f"joint(s) {listing} have no usable effort limit in the URDF; give a "
                "positive <limit effort=...> or pass torque_limits= (a number, one per "
                "actuated joint, or a (lower, upper) pair)"
            )
        return -effort.copy(), effort.copy()
    if np.ndim(torque_limits) == 2:
        pair = np.asarray(torque_limits, dtype=float)
        if pair.shape[0] != 2:
            raise InvalidInputError(
                "torque_limits",
                f"a (lower, upper) pair must have shape (2, {m}), got {pair.shape}",
            )
        lower = as_vector(pair[0], "torque_limits lower", m)
        upper = as_vector(pair[1], "torque_limits upper", m)
        check_bounds(lower, upper, "torque_limits")
        return lower, upper
    limit = as_vector(torque_limits, "torque_limits", m)
    bad = np.flatnonzero(limit <= 0.0)
    if bad.size:
        i = int(bad[0])
        raise InvalidInputError(
            "torque_limits",
            f"joint {names[i]!r} has limit {limit[i]}; symmetric limits must be > 0 "
            "(give a (lower, upper) pair for asymmetric bounds)",
        )
    return -limit, limit


def _actuated_indices(actuated: Sequence[str] | str | None, names: list[str]) -> list[int]:
    """Velocity indices of the actuated joints, in the order given."""
    if actuated is None:
        return list(range(len(names)))
    if not isinstance(actuated, str | Sequence):
        raise InvalidInputError("actuated", f"expected joint names from {names}, got {actuated!r}")
    chosen = [actuated] if isinstance(actuated, str) else list(actuated)
    unknown = [name for name in chosen if name not in names]
    if unknown or not chosen or len(set(chosen)) != len(chosen):
        raise InvalidInputError(
            "actuated",
            f"expected distinct joint names from {names}, got {chosen}",
        )
    return [names.index(name) for name in chosen]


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
        self._model.gravity.linear = _gravity_vector(gravity, np.array(model.gravity.linear))
        self._data = self._model.createData()
        self.visual_model = visual_model
        self.name = model.name if name is None else name
        self.urdf_path = None if urdf_path is None else Path(urdf_path)
        self.joint_names = self._check_joints()
        self._check_inertias()
        self._flow = arc_flow(self._model)  # the compiled arcs (CompiledArcs)
        n = self._nv = self._model.nv
        self._neutral = pin.neutral(self._model)
        self._continuous = self._model.nq != n
        act = _actuated_indices(actuated, self.joint_names)
        self.actuated_joint_names = [self.joint_names[i] for i in act]
        self._actuated = np.array(act, dtype=int)
        self._fully_actuated = act == list(range(n))
        self._jacobian_template = np.zeros((2 * n, 2 * n))
        self._jacobian_template[:n, n:] = np.eye(n)
        lower, upper = _torque_bounds(
            torque_limits, np.array(self._model.effortLimit)[act], self.actuated_joint_names
        )
        self._set_joint_limits()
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
        model, visual = _load_urdf(path, package_dirs)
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
        model, visual = _load_urdf(path, [share], entry.locked_joints)
        return cls(
            model,
            visual,
            gravity=gravity,
            actuated=actuated,
            torque_limits=torque_limits,
            name=name,
            urdf_path=path,
        )

    def _check_joints(self) -> list[str]:
        """Names of the movable joints; raise on joints with other than one DoF."""
        model = self._model
        if model.nv == 0:
            raise RobotModelError(f"robot {self.name!r} has no movable joints")
        for joint, name in zip(model.joints[1:], model.names[1:], strict=True):
            kind = joint.shortname()
            if kind not in _REVOLUTE | _PRISMATIC | _CONTINUOUS:
                what = _UNSUPPORTED_KINDS.get(kind, f"an unsupported ({kind})")
                raise RobotModelError(
                    f"joint {name!r} is {what} joint; lagbang.Robot handles fixed-base "
                    "chains of revolute, continuous and prismatic joints only: attach the "
                    "base to the world with a fixed joint or replace the joint"
                )
        return [str(name) for name in model.names[1:]]

    def _check_inertias(self) -> None:
        """Raise on a body (the links a joint moves) with an impossible inertia, and on a
        joint that moves no mass or inertia (a singular mass matrix everywhere)."""
        model = self._model
        for name, inertia in zip(model.names[1:], model.inertias[1:]):
            mass, rotational = float(inertia.mass), np.array(inertia.inertia, dtype=float)
            finite = np.isfinite(mass) and np.all(np.isfinite(rotational))
            if (
                not finite
                or mass < 0.0
                or np.linalg.eigvalsh(rotational)[0]
                < -1e-9 * max(float(np.abs(rotational).max()), 1e-300)
            ):
                raise RobotModelError(
                    f"the body moved by joint {name!r} has mass {mass!r} kg and rotational "
                    f"inertia {rotational.tolist()} kg·m²; a mass must be finite and >= 0 and "
                    "an inertia symmetric positive semi-definite: fix the link's <inertial>"
                )
        moved = np.zeros(model.nv)
        data = model.createData()
        for q in self._probe_configurations():
            moved = np.maximum(moved, np.nan_to_num(np.diag(pin.crba(model, data, q))))
        for name, value in zip(model.names[1:], moved):
            if not value > 0.0:
                raise RobotModelError(
                    f"joint {name!r} moves no mass or inertia at any configuration tried: "
                    "its acceleration is undefined; give the links it moves a positive mass "
                    "and inertia"
                )

    def _probe_configurations(self, count: int = 4) -> list[Vector]:
        """Pinocchio configurations: neutral, then ``count - 1`` drawn (seeded) within the
        position limits (within ±pi rad or ±1 m where a joint has none)."""
        model = self._model
        lower = np.maximum(model.lowerPositionLimit, -np.pi)
        upper = np.minimum(model.upperPositionLimit, np.pi)
        lower, upper = np.where(lower < upper, lower, -1.0), np.where(lower < upper, upper, 1.0)
        generator = np.random.default_rng(0)
        drawn = [generator.uniform(lower, upper) for _ in range(count - 1)]
        if model.nq != model.nv:  # continuous joints: normalise (cos, sin) pairs
            drawn = [pin.normalize(model, q) for q in drawn]
        return [pin.neutral(model), *drawn]

    def _set_joint_limits(self) -> None:
        model = self._model
        n = self._nv
        self.position_lower = np.full(n, -np.inf)
        self.position_upper = np.full(n, np.inf)
        for i, joint in enumerate(model.joints[1:]):
            lo = model.lowerPositionLimit[joint.idx_q]
            hi = model.upperPositionLimit[joint.idx_q]
            if joint.shortname() not in _CONTINUOUS and lo < hi:
                self.position_lower[i], self.position_upper[i] = lo, hi
        speed = np.array(model.velocityLimit, dtype=float)
        self.velocity_limit = np.where(np.isfinite(speed) & (speed > 0.0), speed, np.inf)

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
        the change of velocity; the slowest joint sets the scale. Measured
        choices: :math:`1/M_{jj}` instead of :math:`(M^{-1})_{jj}` is 5x too long
        on the light double pendulum of example-robot-data (5 N·m), and the sum
        over all torques for every joint made the UR5 shoulder motion's search
        take 6.6 s instead of 0.65 s.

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
