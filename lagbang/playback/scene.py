"""A robot drawn in a meshcat scene, posed or animated from Pinocchio configurations."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ._collada import single_material_geometries
from ._meshcat import DaeMeshGeometry, MeshcatVisualizer, meshcat
from .motion import check_motion, resample


class _Visualizer(MeshcatVisualizer):
    """Pinocchio's visualizer, with DAE meshes split so that meshcat draws all their parts
    (:mod:`lagbang.playback._collada`)."""

    def loadMeshFromFile(self, geometry_object: pin.GeometryObject) -> object:  # noqa: N802
        mesh = super().loadMeshFromFile(geometry_object)
        if isinstance(mesh, DaeMeshGeometry):
            mesh.dae_raw = single_material_geometries(mesh.dae_raw)
        return mesh


class RobotScene:
    """A robot loaded into a meshcat viewer by Pinocchio's ``MeshcatVisualizer``.

    Only Pinocchio's mesh loading and ``display`` are used: its camera helpers call
    methods that meshcat 0.3.2 lacks, so :meth:`set_camera` talks to meshcat directly.
    DAE meshes whose geometries have several materials are split first, since meshcat
    0.3.2 draws nothing of such a geometry (:mod:`lagbang.playback._collada`).

    Parameters
    ----------
    visualizer
        A ``meshcat.Visualizer`` connected to a server, e.g.
        :meth:`lagbang.playback.MeshcatServer.visualizer`.
    model
        Pinocchio model of the robot.
    visual_model
        Visual geometry of the robot, as loaded by ``pin.buildModelsFromUrdf(...,
        geometry_types=pin.GeometryType.VISUAL)``. It is not modified.
    name
        Name of the robot's node under ``/meshcat`` in the scene.
    """

    def __init__(
        self,
        visualizer: meshcat.Visualizer,
        model: pin.Model,
        visual_model: pin.GeometryModel,
        *,
        name: str = "robot",
    ) -> None:
        self.visualizer = visualizer
        self.model = model
        self.visual_model = visual_model
        self.name = name
        self._viz = _Visualizer(model, visual_model=visual_model)
        self._viz.initViewer(viewer=visualizer)
        self._viz.loadViewerModel(rootNodeName=name)
        self._data = model.createData()
        self._geometry_data = visual_model.createData()

    @property
    def path(self) -> str:
        """Scene path of the robot's node, e.g. ``"/meshcat/robot"``."""
        return self.visualizer[self.name].path.lower()

    def display(self, configuration: ArrayLike) -> None:
        """Pose the robot.

        Parameters
        ----------
        configuration
            Configuration in Pinocchio's format, shape (nq,).
        """
        self._viz.display(np.asarray(configuration, dtype=float))

    def set_camera(self, position: ArrayLike) -> None:
        """Place the camera at ``position``, looking at the world origin.

        meshcat 0.3.2's orbit controls always aim at the world origin (they call
        ``lookAt`` with a world-frame target), so only the position can be chosen; the
        user can still orbit and zoom.

        Parameters
        ----------
        position
            Camera position, shape (3,), world frame, in [m].
        """
        x, y, z = np.asarray(position, dtype=float).reshape(3)
        # The camera node is rotated to three.js's y-up frame: world (x, y, z) -> (x, z, -y).
        self.visualizer["/Cameras/default/rotated/<object>"].set_property("position", [x, z, -y])

    def set_animation(
        self,
        times: ArrayLike,
        configurations: ArrayLike,
        *,
        fps: float = 30.0,
        play: bool = True,
        loop: bool = True,
    ) -> meshcat.animation.Animation:
        """Send the motion to the viewer as one meshcat animation, scrubbable in its GUI.

        Parameters
        ----------
        times
            Sample times, shape (N,), strictly increasing, in [s].
        configurations
            Configurations in Pinocchio's format, shape (N, nq).
        fps
            Key-frame rate of the animation, in [1/s]; configurations are interpolated
            between samples.
        play
            Whether the browser starts playing the animation when it receives it.
        loop
            Whether the animation repeats forever, rather than playing once.

        Returns
        -------
        :
            The animation that was sent.
        """
        checked_times, checked_q = check_motion(self.model, times, configurations)
        frame_times, frame_q = resample(self.model, checked_times, checked_q, fps)
        animation = self.build_animation(frame_times - frame_times[0], frame_q, fps)
        self.visualizer.set_animation(animation, play=play, repetitions=math.inf if loop else 1)
        return animation

    def build_animation(
        self,
        frame_times: NDArray[np.float64],
        frame_configurations: NDArray[np.float64],
        fps: float,
    ) -> meshcat.animation.Animation:
        """Key-frame every visual geometry's pose at each frame.

        Parameters
        ----------
        frame_times
            Times of the key frames from the start of the animation, shape (M,), in [s].
        frame_configurations
            Configurations at those times, shape (M, nq).
        fps
            Frame rate meshcat uses to convert frame numbers to time, in [1/s].

        Returns
        -------
        :
            One clip per geometry with position, quaternion and scale tracks.
        """
        animation = meshcat.animation.Animation(default_framerate=fps)
        for t, q in zip(frame_times, frame_configurations, strict=True):
            pin.forwardKinematics(self.model, self._data, q)
            pin.updateGeometryPlacements(
                self.model, self._data, self.visual_model, self._geometry_data
            )
            frame = animation.at_frame(self.visualizer, float(t * fps))
            for geometry, placement in zip(
                self.visual_model.geometryObjects, self._geometry_data.oMg, strict=True
            ):
                node = frame[self._viz.getViewerNodeName(geometry, pin.GeometryType.VISUAL)]
                # three.js order is (x, y, z, w), as Eigen's coeffs().
                quaternion = pin.Quaternion(placement.rotation).coeffs()
                node.set_property("position", "vector3", placement.translation.tolist())
                node.set_property("quaternion", "quaternion", quaternion.tolist())
                node.set_property("scale", "vector3", np.asarray(geometry.meshScale).tolist())
        return animation
