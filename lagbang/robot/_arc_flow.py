"""The compiled arc integrator of a :class:`lagbang.Robot`, built from its Pinocchio model.

:mod:`lagbang._flow` (``src/flow.cpp``) rebuilds the model in C++ from plain arrays
rather than sharing the ``pin`` wheel's C++ objects, so the extension depends on
Pinocchio's headers only and on no binary interface of the installed wheel.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .._flow import JOINT_KINDS, ArcFlow

#: Joint models whose axis the C++ side needs; the others are fixed by their name.
_UNALIGNED = {kind for kind, (_, needs_axis) in JOINT_KINDS.items() if needs_axis}


def arc_flow(model: pin.Model) -> ArcFlow:
    """An :class:`ArcFlow` with the joints, inertias, armature and gravity of ``model``.

    Parameters
    ----------
    model
        A fixed-base model of one-DoF revolute, prismatic and continuous joints
        (as :class:`lagbang.Robot` accepts), with its gravity set.
    """
    joints = list(model.joints)[1:]
    kinds = [joint.shortname() for joint in joints]
    # Axes from each joint's motion subspace S = [linear; angular] (pin 4.1 exposes no
    # ``axis`` on JointModelRevoluteUnboundedUnaligned): angular for revolute kinds.
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    subspaces = [np.array(joint.S, dtype=float).ravel() for joint in list(data.joints)[1:]]
    axes = [
        (s[:3] if "Prismatic" in kind else s[3:]) if kind in _UNALIGNED else np.zeros(3)
        for s, kind in zip(subspaces, kinds, strict=True)
    ]
    placements = list(model.jointPlacements)[1:]
    inertias = list(model.inertias)[1:]
    return ArcFlow(
        kinds=kinds,
        parents=[int(parent) for parent in list(model.parents)[1:]],
        axes=axes,
        rotations=[np.array(placement.rotation) for placement in placements],
        translations=[np.array(placement.translation) for placement in placements],
        masses=[float(inertia.mass) for inertia in inertias],
        levers=[np.array(inertia.lever) for inertia in inertias],
        inertias=[np.array(inertia.inertia) for inertia in inertias],
        armature=np.array(model.armature, dtype=float),
        gravity=np.array(model.gravity.linear, dtype=float),
    )
