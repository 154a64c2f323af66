r"""Forward dynamics of a :class:`pinocchio.Model` as a CasADi expression.

Pinocchio's CasADi bindings (``pinocchio.casadi``) are not part of the PyPI ``pin``
4.1 wheel, so the direct transcription writes the dynamics itself from the model's
joint placements, motion subspaces, link inertias and gravity: the recursive
Newton-Euler algorithm (Featherstone's RNEA, in Pinocchio's conventions: spatial
vectors ``[linear; angular]``, ``oMi = oMparent * jointPlacement * jointTransform(q)``),
the mass matrix from ``nv`` RNEA calls with unit accelerations and no velocity or
gravity, and

.. math::

    \ddot q = M(q)^{-1} \left(\tau - h(q, \dot q)\right),\qquad
    h(q, \dot q) = \mathrm{RNEA}(q, \dot q, 0).

Only one-DoF revolute and prismatic joints (any axis) are handled: those of the
robots of :mod:`velocity_motions`. :func:`check_against_pinocchio` compares both
functions with Pinocchio (``tests/test_velocity_peers.py``: to 1e-10 on UR5 and Panda).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

try:
    import casadi as ca
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError(
        "the velocity-limit peers need CasADi + IPOPT, which is not installed: install it "
        'by `pip install -e ".[bench]"` (or `pip install casadi`)'
    ) from exc

Vector = NDArray[np.float64]

#: Joint models with a constant motion subspace that :func:`symbolic_rnea` writes out.
REVOLUTE = {"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"}
PRISMATIC = {"JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned"}


@dataclass(frozen=True)
class _Joint:
    """One joint of the tree: parent, placement, axis and the inertia of its body."""

    parent: int  # index in the list of joints, -1 for the universe
    rotation: Vector  # (3, 3) jointPlacement.rotation
    translation: Vector  # (3,) jointPlacement.translation
    axis: Vector  # (3,) unit axis in the joint frame
    revolute: bool
    mass: float
    lever: Vector  # (3,) centre of mass in the joint frame [m]
    inertia: Vector  # (3, 3) rotational inertia about the centre of mass [kg·m²]


def _joints(model: pin.Model) -> list[_Joint]:
    if model.nq != model.nv:
        raise ValueError(f"model {model.name!r} has nq != nv: continuous joints are not handled")
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    joints = []
    for i in range(1, model.njoints):
        kind = model.joints[i].shortname()
        if kind not in REVOLUTE | PRISMATIC:
            raise ValueError(
                f"joint {model.names[i]!r} is a {kind}; symbolic_rnea handles one-DoF "
                f"revolute and prismatic joints only: {sorted(REVOLUTE | PRISMATIC)}"
            )
        S = np.asarray(data.joints[i].S, dtype=float).ravel()
        revolute = kind in REVOLUTE
        axis = S[3:] if revolute else S[:3]
        placement, body = model.jointPlacements[i], model.inertias[i]
        joints.append(
            _Joint(
                parent=int(model.parents[i]) - 1,
                rotation=np.array(placement.rotation),
                translation=np.array(placement.translation),
                axis=axis / np.linalg.norm(axis),
                revolute=revolute,
                mass=float(body.mass),
                lever=np.array(body.lever),
                inertia=np.array(body.inertia),
            )
        )
    return joints


def _cross(a: ca.SX, b: ca.SX) -> ca.SX:
    return ca.vertcat(
        a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]
    )


def _hat(u: Vector) -> Vector:
    return np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])


def _inertia_times(joint: _Joint, lin: ca.SX, ang: ca.SX) -> tuple[ca.SX, ca.SX]:
    """The spatial inertia of ``joint``'s body times the motion ``[lin; ang]``."""
    c = ca.SX(joint.lever)
    f = joint.mass * (lin - _cross(c, ang))
    return f, ca.SX(joint.inertia) @ ang + _cross(c, f)


def symbolic_rnea(
    model: pin.Model, q: ca.SX, v: ca.SX, a: ca.SX, *, gravity: bool = True
) -> ca.SX:
    r"""Joint torques :math:`\tau = M(q) \ddot q + h(q, \dot q)` [N·m or N], shape (nv,).

    The same quantity as ``pinocchio.rnea(model, data, q, v, a)``, as a CasADi
    expression in ``q``, ``v``, ``a`` (each shape (nv,)); ``gravity=False`` drops
    ``model.gravity``.
    """
    joints = _joints(model)
    zero = ca.SX.zeros(3)
    g = np.array(model.gravity.linear) if gravity else np.zeros(3)
    base = (ca.SX(-g), zero)  # the base accelerates upwards instead of gravity acting
    R_list: list[ca.SX] = []  # placements of each joint in its parent's frame
    p_list: list[ca.SX] = []
    vel: list[tuple[ca.SX, ca.SX]] = []  # spatial velocity, acceleration, force per body
    acc: list[tuple[ca.SX, ca.SX]] = []
    force: list[list[ca.SX]] = []
    for i, joint in enumerate(joints):
        K, placement = ca.SX(_hat(joint.axis)), ca.SX(joint.rotation)
        if joint.revolute:  # Rodrigues' formula
            Rj = ca.SX.eye(3) + ca.sin(q[i]) * K + (1.0 - ca.cos(q[i])) * (K @ K)
            R, p = placement @ Rj, ca.SX(joint.translation)
        else:
            R = placement
            p = ca.SX(joint.translation) + ca.SX(joint.rotation @ joint.axis) * q[i]
        Rt = R.T
        if joint.parent < 0:
            v_lin, v_ang, a_lin, a_ang = zero, zero, base[0], base[1]
        else:
            v_lin, v_ang = vel[joint.parent]
            a_lin, a_ang = acc[joint.parent]
        # parent -> child: actInv of the placement (R, p)
        v_lin, v_ang = Rt @ (v_lin - _cross(p, v_ang)), Rt @ v_ang
        a_lin, a_ang = Rt @ (a_lin - _cross(p, a_ang)), Rt @ a_ang
        s_lin = zero if joint.revolute else ca.SX(joint.axis)
        s_ang = ca.SX(joint.axis) if joint.revolute else zero
        v_lin, v_ang = v_lin + s_lin * v[i], v_ang + s_ang * v[i]
        # a += S qdd + v x (S qd)
        a_lin = a_lin + s_lin * a[i] + (_cross(v_ang, s_lin) + _cross(v_lin, s_ang)) * v[i]
        a_ang = a_ang + s_ang * a[i] + _cross(v_ang, s_ang) * v[i]
        f_lin, f_ang = _inertia_times(joint, a_lin, a_ang)
        h_lin, h_ang = _inertia_times(joint, v_lin, v_ang)
        # f = I a + v x* (I v)
        f_lin = f_lin + _cross(v_ang, h_lin)
        f_ang = f_ang + _cross(v_ang, h_ang) + _cross(v_lin, h_lin)
        R_list.append(R)
        p_list.append(p)
        vel.append((v_lin, v_ang))
        acc.append((a_lin, a_ang))
        force.append([f_lin, f_ang])
    tau = [ca.SX(0.0)] * len(joints)
    for i in reversed(range(len(joints))):
        joint = joints[i]
        f_lin, f_ang = force[i]
        axis = ca.SX(joint.axis)
        tau[i] = ca.dot(axis, f_ang if joint.revolute else f_lin)
        if joint.parent >= 0:  # child -> parent: act of the placement on the force
            R, p = R_list[i], p_list[i]
            lin = R @ f_lin
            ang = R @ f_ang + _cross(p, lin)
            force[joint.parent][0] = force[joint.parent][0] + lin
            force[joint.parent][1] = force[joint.parent][1] + ang
    return ca.vertcat(*tau)


def forward_dynamics(model: pin.Model) -> ca.Function:
    r"""``ca.Function`` ``(x = [q; v] (2 nv,), tau (nv,)) -> xdot = [v; a] (2 nv,)``.

    :math:`a = M(q)^{-1} (\tau - h(q, v))`, :math:`M` from ``nv`` RNEA calls with
    unit accelerations (no velocity, no gravity), :math:`h` from one RNEA call
    with zero acceleration, and the solve by CasADi's symbolic ``solve``.
    """
    n = model.nv
    x, tau = ca.SX.sym("x", 2 * n), ca.SX.sym("tau", n)
    q, v = x[:n], x[n:]
    zeros = ca.SX.zeros(n)
    unit = np.eye(n)
    M = ca.horzcat(
        *[symbolic_rnea(model, q, zeros, ca.SX(unit[j]), gravity=False) for j in range(n)]
    )
    M = 0.5 * (M + M.T)  # exactly symmetric, as CRBA's
    h = symbolic_rnea(model, q, v, zeros)
    a = ca.solve(M, tau - h)
    name = model.name + "_dynamics"
    return ca.Function(name, [x, tau], [ca.vertcat(v, a)], ["x", "tau"], ["xdot"])


def check_against_pinocchio(
    model: pin.Model, samples: int = 20, seed: int = 0
) -> tuple[float, float]:
    """Largest errors of :func:`symbolic_rnea` and :func:`forward_dynamics` on random states.

    ``samples`` random ``(q, v, a, tau)`` (positions within ±π or the joint limits,
    velocities and accelerations within ±3) compared with ``pinocchio.rnea`` and
    ``pinocchio.aba``: returns the maxima of ``|tau - rnea|`` [N·m] and of
    ``|a - aba|`` [rad/s²] relative to ``max(1, |aba|)``.
    """
    n = model.nv
    data = model.createData()
    rng = np.random.default_rng(seed)
    q, v, a = ca.SX.sym("q", n), ca.SX.sym("v", n), ca.SX.sym("a", n)
    rnea = ca.Function("rnea", [q, v, a], [symbolic_rnea(model, q, v, a)])
    dynamics = forward_dynamics(model)
    lo = np.maximum(model.lowerPositionLimit, -np.pi)
    hi = np.minimum(model.upperPositionLimit, np.pi)
    rnea_error = aba_error = 0.0
    for _ in range(samples):
        qs, vs, acs = rng.uniform(lo, hi), rng.uniform(-3, 3, n), rng.uniform(-3, 3, n)
        taus = rng.uniform(-1, 1, n) * model.effortLimit
        tau = rnea(qs, vs, acs).full().ravel()
        rnea_error = max(
            rnea_error, float(np.max(np.abs(tau - pin.rnea(model, data, qs, vs, acs))))
        )
        accel = dynamics(np.concatenate([qs, vs]), taus).full().ravel()[n:]
        expected = pin.aba(model, data, qs, vs, taus)
        scale = max(1.0, float(np.max(np.abs(expected))))
        aba_error = max(aba_error, float(np.max(np.abs(accel - expected))) / scale)
    return rnea_error, aba_error
