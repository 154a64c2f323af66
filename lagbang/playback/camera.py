"""A camera position that frames a robot motion in meshcat's viewer.

meshcat 0.3.2 aims its camera at the world origin (its orbit controls call
``lookAt`` with a world-frame target), so only the position can be chosen. Its
default position, 3 m along +x, shows a small arm tiny and a planar robot
moving in the x-z plane (the thesis's double pendulum) edge-on, as a line.
:func:`framing_camera` looks from a three-quarter direction, or square onto the
plane of a planar motion, from just far enough that every frame and visual
geometry of the robot, at every sampled configuration, lies inside the view.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ..exceptions import InvalidInputError

#: meshcat's default camera: a three.js PerspectiveCamera with a 75 deg vertical
#: field of view.
FIELD_OF_VIEW_DEG = 75.0
#: The direction [x, y, z] a non-planar motion is seen from (world frame, z up).
THREE_QUARTER = np.array([1.0, 0.8, 0.6]) / math.sqrt(2.0)
#: A motion whose sphere centres spread less than this fraction of their largest
#: spread off their best-fitting plane through the origin (and not along a line)
#: is planar.
PLANAR = 0.05


def _motion_spheres(
    model: pin.Model,
    configurations: ArrayLike,
    visual_model: pin.GeometryModel | None,
    samples: int = 50,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Centres (K, 3) [m] and radii (K,) [m] of spheres that hold the robot at up to
    ``samples`` configurations spread over the motion: every frame of ``model`` as a
    point (radius 0), every visual geometry as the bounding sphere of its local box."""
    q = np.asarray(configurations, dtype=float).reshape(-1, model.nq)
    data = model.createData()
    local: list[tuple[NDArray[np.float64], float]] = []
    geometry_data = None
    if visual_model is not None:
        geometry_data = visual_model.createData()
        for geometry in visual_model.geometryObjects:
            geometry.geometry.computeLocalAABB()
            local.append((np.array(geometry.geometry.aabb_center), geometry.geometry.aabb_radius))
    centres, radii = [np.zeros(3)], [0.0]
    for index in np.unique(np.linspace(0, q.shape[0] - 1, min(samples, q.shape[0])).round()):
        pin.framesForwardKinematics(model, data, q[int(index)])
        centres.extend(frame.translation for frame in data.oMf)
        radii.extend([0.0] * len(data.oMf))
        if visual_model is not None and geometry_data is not None:
            pin.updateGeometryPlacements(model, data, visual_model, geometry_data)
            for (centre, radius), placement in zip(local, geometry_data.oMg, strict=True):
                centres.append(placement.act(centre))
                radii.append(radius)
    return np.array(centres), np.array(radii)


def framing_camera(
    model: pin.Model,
    configurations: ArrayLike,
    visual_model: pin.GeometryModel | None = None,
    *,
    fill: float = 0.95,
    min_distance: float = 0.3,
) -> NDArray[np.float64]:
    """Camera position [m] from which meshcat's view, aimed at the origin, holds the motion.

    The robot is bounded by spheres at up to 50 configurations spread over the
    motion: every frame of ``model`` as a point, every visual geometry as the
    bounding sphere of its local box. The direction is :data:`THREE_QUARTER`,
    or for a planar motion (every sphere centre within :data:`PLANAR` of a plane
    through the origin) the plane's normal on the same side, tilted a quarter
    of the way towards it, so the plane is seen nearly square on. The distance
    is the smallest at which every sphere at every sampled configuration is
    within ``fill`` of half the field of view from the line of sight.

    Parameters
    ----------
    model
        Pinocchio model of the robot.
    configurations
        Configurations in Pinocchio's format, shape (N, nq).
    visual_model
        Visual geometry of the robot; without it only the frames are framed.
    fill
        Largest angle of a sphere's edge from the line of sight, as a fraction of
        half the vertical field of view (:data:`FIELD_OF_VIEW_DEG`).
    min_distance
        Closest camera distance from the origin [m].

    Returns
    -------
    ndarray, shape (3,)
        Camera position in the world frame [m], for
        :meth:`lagbang.playback.RobotScene.set_camera`.

    Raises
    ------
    InvalidInputError
        If ``fill`` is not in (0, 1] or ``min_distance`` is not positive.
    """
    if not 0.0 < fill <= 1.0:
        raise InvalidInputError("fill", f"must be a fraction in (0, 1], got {fill!r}")
    if not (math.isfinite(min_distance) and min_distance > 0.0):
        raise InvalidInputError("min_distance", f"must be a distance > 0 m, got {min_distance!r}")
    centres, radii = _motion_spheres(model, configurations, visual_model)
    direction = THREE_QUARTER
    _, spread, axes = np.linalg.svd(centres)
    if spread[0] > 0.0 and spread[-1] <= PLANAR * spread[0] and spread[1] > PLANAR * spread[0]:
        normal = axes[-1] if axes[-1] @ THREE_QUARTER >= 0.0 else -axes[-1]
        direction = 0.75 * normal + 0.25 * THREE_QUARTER
        direction = direction / np.linalg.norm(direction)
    along = centres @ direction
    across = np.linalg.norm(centres - np.outer(along, direction), axis=1)
    half_angle = math.radians(fill * FIELD_OF_VIEW_DEG / 2.0)

    def widest(distance: float) -> float:
        """Largest angle [rad] from the line of sight to a sphere's edge, seen from
        ``distance`` along ``direction``; it falls as the camera backs away."""
        depth = distance - along
        reach = np.hypot(across, depth)
        return float(np.max(np.arctan2(across, depth) + np.arcsin(np.minimum(1.0, radii / reach))))

    # bracket, then bisect: the closest distance at which every sphere is in view
    near = max(min_distance, float(np.max(along + radii)) + 1e-6)
    far = near + float(np.max(across + radii)) / math.tan(half_angle) + float(np.max(radii))
    if widest(near) <= half_angle:
        return near * direction
    while widest(far) > half_angle:
        far *= 2.0
    for _ in range(60):
        middle = 0.5 * (near + far)
        near, far = (middle, far) if widest(middle) > half_angle else (near, middle)
    return far * direction
