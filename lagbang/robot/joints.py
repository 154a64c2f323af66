"""The joints of a Pinocchio model as :class:`~lagbang.Robot` takes them: their kinds,
mass and inertia checks, position and speed limits, torque bounds and the actuated ones."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from .._flow import JOINT_KINDS
from .._validation import as_array, as_vector, check_bounds
from ..exceptions import InvalidInputError, RobotModelError

Vector = NDArray[np.float64]

#: Pinocchio joint models with one degree of freedom that :class:`Robot` accepts, by family:
#: those the compiled arcs build (``src/flow.cpp``'s table).
REVOLUTE, PRISMATIC, CONTINUOUS = (
    {kind for kind, (family, _) in JOINT_KINDS.items() if family == name}
    for name in ("revolute", "prismatic", "continuous")
)
UNSUPPORTED_KINDS = {
    "JointModelFreeFlyer": "a floating base (free-flyer)",
    "JointModelSpherical": "a spherical",
    "JointModelSphericalZYX": "a spherical",
    "JointModelPlanar": "a planar",
    "JointModelTranslation": "a translation",
}


def check_joints(model: pin.Model, robot: str) -> list[str]:
    """Names of the movable joints; raise on joints with other than one DoF."""
    if model.nv == 0:
        raise RobotModelError(f"robot {robot!r} has no movable joints")
    for joint, name in zip(model.joints[1:], model.names[1:], strict=True):
        kind = joint.shortname()
        if kind not in REVOLUTE | PRISMATIC | CONTINUOUS:
            what = UNSUPPORTED_KINDS.get(kind, f"an unsupported ({kind})")
            raise RobotModelError(
                f"joint {name!r} is {what} joint; lagbang.Robot handles fixed-base "
                "chains of revolute, continuous and prismatic joints only: attach the "
                "base to the world with a fixed joint or replace the joint"
            )
    return [str(name) for name in model.names[1:]]


def check_inertias(model: pin.Model) -> None:
    """Raise on a body (the links a joint moves) with an impossible inertia, and on a
    joint that moves no mass or inertia (a singular mass matrix everywhere)."""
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
    for q in probe_configurations(model):
        moved = np.maximum(moved, np.nan_to_num(np.diag(pin.crba(model, data, q))))
    for name, value in zip(model.names[1:], moved):
        if not value > 0.0:
            raise RobotModelError(
                f"joint {name!r} moves no mass or inertia at any configuration tried: "
                "its acceleration is undefined; give the links it moves a positive mass "
                "and inertia"
            )


def probe_configurations(model: pin.Model, count: int = 4) -> list[Vector]:
    """Pinocchio configurations: neutral, then ``count - 1`` drawn (seeded) within the
    position limits (within ±pi rad or ±1 m where a joint has none)."""
    lower = np.maximum(model.lowerPositionLimit, -np.pi)
    upper = np.minimum(model.upperPositionLimit, np.pi)
    lower, upper = np.where(lower < upper, lower, -1.0), np.where(lower < upper, upper, 1.0)
    generator = np.random.default_rng(0)
    drawn = [generator.uniform(lower, upper) for _ in range(count - 1)]
    if model.nq != model.nv:  # continuous joints: normalise (cos, sin) pairs
        drawn = [pin.normalize(model, q) for q in drawn]
    return [pin.neutral(model), *drawn]


def joint_limits(model: pin.Model) -> tuple[Vector, Vector, Vector]:
    """Position limits [rad or m] (±inf for continuous joints and empty limits) and speed
    limits [rad/s or m/s] (inf where the URDF gives none) of every joint, shape (nv,) each."""
    n = model.nv
    position_lower = np.full(n, -np.inf)
    position_upper = np.full(n, np.inf)
    for i, joint in enumerate(model.joints[1:]):
        lo = model.lowerPositionLimit[joint.idx_q]
        hi = model.upperPositionLimit[joint.idx_q]
        if joint.shortname() not in CONTINUOUS and lo < hi:
            position_lower[i], position_upper[i] = lo, hi
    speed = np.array(model.velocityLimit, dtype=float)
    return (
        position_lower,
        position_upper,
        np.where(np.isfinite(speed) & (speed > 0.0), speed, np.inf),
    )


def gravity_vector(gravity: float | ArrayLike | None, default: Vector) -> Vector:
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


def torque_bounds(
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


def actuated_indices(actuated: Sequence[str] | str | None, names: list[str]) -> list[int]:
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
