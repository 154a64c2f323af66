r"""Active constraints and Rosen's gradient projection (eqs. 3.4-3.14).

Constraints are rows of :math:`N T \le b`, each row a unit outward normal
(the thesis's :math:`B^T`, eq. 3.3).
"""

from __future__ import annotations

from typing import cast

import numpy as np
from numpy.typing import NDArray

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]


def active_constraints(normals: Matrix, offsets: Vector, T: Vector, tol: float) -> list[int]:
    """Indices of constraints with ``N_i T >= b_i - tol`` (on or beyond their boundary)."""
    slack = offsets - normals @ T
    return [int(i) for i in np.flatnonzero(slack <= tol)]


def independent(normals: Matrix, active: list[int]) -> list[int]:
    """A linearly independent subset of ``active``.

    Coincident switches can make active constraints linearly dependent.
    """
    chosen: list[int] = []
    for i in active:
        trial = normals[chosen + [i]]
        if np.linalg.matrix_rank(trial, tol=1e-10) == len(chosen) + 1:
            chosen.append(i)
    return chosen


def projection(normals: Matrix, active: list[int]) -> tuple[Matrix, Matrix]:
    r"""Projector onto the active constraints' intersection and :math:`(B_a^T B_a)^{-1}`.

    .. math:: P = I - B_a (B_a^T B_a)^{-1} B_a^T \quad \text{(eq. 3.8)}

    Returns
    -------
    P : ndarray, shape (p, p)
    gram_inv : ndarray, shape (k, k)
    """
    p = normals.shape[1]
    if not active:
        return np.eye(p), np.zeros((0, 0))
    Ba = normals[active].T
    gram_inv = cast(Matrix, np.linalg.inv(Ba.T @ Ba))  # numpy's stubs: floating[Any]
    return np.eye(p) - Ba @ gram_inv @ Ba.T, gram_inv


def multipliers(normals: Matrix, active: list[int], gram_inv: Matrix, gradient: Vector) -> Vector:
    r""":math:`R = (B_a^T B_a)^{-1} B_a^T \partial C/\partial T` (eq. 3.11).

    A positive component means the gradient pushes into the admissible side of
    that constraint, which can then be dropped.
    """
    if not active:
        return np.zeros(0)
    return gram_inv @ (normals[active] @ gradient)


def step_limit(
    normals: Matrix, offsets: Vector, T: Vector, direction: Vector, inactive: list[int]
) -> tuple[float, int | None]:
    r"""Largest step along ``direction`` before an inactive constraint is hit (eq. 3.14).

    .. math:: \delta_i^* = (b_i - N_i^T T) / N_i^T d

    Returns
    -------
    delta_max : float
        ``inf`` when no inactive constraint lies ahead.
    blocking : int or None
        Index of the constraint reached first.
    """
    if not inactive:
        return np.inf, None
    rates = normals[inactive] @ direction
    slack = offsets[inactive] - normals[inactive] @ T
    ahead = rates > 1e-15
    if not np.any(ahead):
        return np.inf, None
    deltas = np.where(ahead, np.maximum(slack, 0.0) / np.where(ahead, rates, 1.0), np.inf)
    k = int(np.argmin(deltas))
    return float(deltas[k]), inactive[k]
