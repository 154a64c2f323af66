"""Tests of lagbang.playback: server lifecycle, live viewer and offline HTML export.

Browser tests drive the Debian ``chromium`` binary headless over the DevTools protocol
with the ``websocket-client`` package, open the UR5 of example-robot-data and compare
screenshots taken at two animation times and with the robot hidden.
"""

from __future__ import annotations

import base64
import importlib.metadata
import io
import itertools
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import textwrap
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from lagbang.exceptions import InvalidInputError
from lagbang.playback import MeshcatServer, MeshcatServerError, RobotScene, play, write_html
from lagbang.playback.camera import FIELD_OF_VIEW_DEG, framing_camera
from lagbang.playback.motion import check_motion, resample

CHROMIUM = "/usr/bin/chromium"
UR5_URDF = "cmeel.prefix/share/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf"
# Distinct pixels needed to call two screenshots different (of 400 x 300).
MIN_CHANGED_PIXELS = 200


def ur5_paths() -> tuple[Path, Path]:
    """The UR5 URDF and the folder that ``package://example-robot-data`` lives in."""
    urdf = Path(importlib.metadata.distribution("example-robot-data").locate_file(UR5_URDF))
    return urdf, urdf.parents[4]


def load_ur5() -> tuple[pin.Model, pin.GeometryModel]:
    urdf, package_dir = ur5_paths()
    model, visual_model = pin.buildModelsFromUrdf(
        str(urdf), [str(package_dir)], geometry_types=pin.GeometryType.VISUAL
    )
    return model, visual_model


def ur5_motion() -> tuple[np.ndarray, np.ndarray]:
    """A 2 s swing of all six joints, sampled every 0.1 s."""
    times = np.linspace(0.0, 2.0, 21)
    configurations = np.outer(np.sin(0.5 * np.pi * times), [1.5, -1.0, 1.2, 0.5, 1.0, 0.0])
    return times, configurations


@pytest.fixture(scope="module")
def ur5() -> tuple[pin.Model, pin.GeometryModel]:
    return load_ur5()


@pytest.fixture(scope="module")
def motion() -> tuple[np.ndarray, np.ndarray]:
    return ur5_motion()


# --------------------------------------------------------------------------- processes


def children(pid: int) -> set[int]:
    """Pids of the live (not zombie) child processes of ``pid``."""
    found = set()
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            found.add(int(stat.parent.name))
    return found


def alive(pid: int) -> bool:
    """Whether ``pid`` exists and is not a zombie."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def wait_until_gone(pids: set[int], timeout: float = 5.0) -> set[int]:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and any(alive(pid) for pid in pids):
        time.sleep(0.05)
    return {pid for pid in pids if alive(pid)}


# --------------------------------------------------------------------------- Chromium


class Chromium:
    """Headless Chromium driven over the DevTools protocol (one browser, many tabs)."""

    def __init__(self) -> None:
        import websocket  # websocket-client

        self.user_data_dir = tempfile.mkdtemp(prefix="lagbang-chromium-")
        self.process = subprocess.Popen(
            [
                CHROMIUM,
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
                "--no-first-run",
                "--disable-quic",
                f"--user-data-dir={self.user_data_dir}",
                "--remote-debugging-port=0",
                "about:blank",
            ],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
        try:
            port, browser_path = self._devtools_address(timeout=20.0)
            self.socket = websocket.create_connection(
                f"ws://127.0.0.1:{port}{browser_path}", timeout=30, suppress_origin=True
            )
        except BaseException:
            self.close()
            raise
        self._ids = itertools.count(1)
        self.events: list[dict[str, Any]] = []

    def _devtools_address(self, timeout: float) -> tuple[str, str]:
        port_file = Path(self.user_data_dir, "DevToolsActivePort")
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if port_file.exists():
                lines = port_file.read_text().split()
                if len(lines) >= 2:
                    return lines[0], lines[1]
            if self.process.poll() is not None:
                raise RuntimeError(f"chromium exited with code {self.process.returncode}")
            time.sleep(0.05)
        raise TimeoutError("chromium did not write DevToolsActivePort")

    def send(self, method: str, params: dict[str, Any] | None = None, session: str = "") -> Any:
        message_id = next(self._ids)
        message: dict[str, Any] = {"id": message_id, "method": method, "params": params or {}}
        if session:
            message["sessionId"] = session
        self.socket.send(json.dumps(message))
        while True:
            reply = json.loads(self.socket.recv())
            if reply.get("id") != message_id:
                self.events.append(reply)
                continue
            if "error" in reply:
                raise RuntimeError(f"{method}: {reply['error']}")
            return reply["result"]

    def open(self, url: str) -> Page:
        target = self.send("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = self.send("Target.attachToTarget", {"targetId": target, "flatten": True})
        page = Page(self, session["sessionId"])
        page.send(
            "Emulation.setDeviceMetricsOverride",
            {"width": 400, "height": 300, "deviceScaleFactor": 1, "mobile": False},
        )
        page.send("Network.enable")
        page.send("Page.navigate", {"url": url})
        return page

    def close(self) -> None:
        if getattr(self, "socket", None) is not None:
            self.socket.close()
        if self.process.poll() is None:
            os.killpg(self.process.pid, signal.SIGKILL)
        self.process.wait(timeout=10)
        shutil.rmtree(self.user_data_dir, ignore_errors=True)


class Page:
    """One tab: evaluate JavaScript, wait for the robot, seek, hide and screenshot."""

    def __init__(self, browser: Chromium, session: str) -> None:
        self.browser = browser
        self.session = session

    def send(self, method: str, params: dict[str, Any] | None = None) -> Any:
        return self.browser.send(method, params, self.session)

    def evaluate(self, expression: str) -> Any:
        result = self.send(
            "Runtime.evaluate",
            {"expression": expression, "returnByValue": True, "awaitPromise": True},
        )
        if "exceptionDetails" in result:
            raise RuntimeError(result["exceptionDetails"])
        return result["result"].get("value")

    def mesh_count(self, path: str) -> int:
        """Meshes under the scene node at ``path`` (-1 while the viewer is not ready)."""
        return int(
            self.evaluate(
                f"""(() => {{
                if (typeof viewer === 'undefined') return -1;
                let node = viewer.scene_tree;
                for (const name of {json.dumps(path.strip("/").split("/"))}) {{
                    if (!(name in node.children)) return -1;
                    node = node.children[name];
                }}
                let count = 0;
                node.object.traverse(o => {{ if (o.isMesh) count++; }});
                return count;
            }})()"""
            )
        )

    def undrawable_parts(self, path: str) -> tuple[int, int]:
        """(parts, parts without a material three.js can draw) of the meshes under ``path``.

        A part is a mesh, or one group of a mesh with an array of materials; a group
        whose material is itself an array (meshcat's merge of a multi-material DAE
        geometry) draws nothing."""
        parts, bad = self.evaluate(
            f"""(() => {{
                let node = viewer.scene_tree.find({json.dumps(path.strip("/").split("/"))});
                let parts = 0, bad = 0;
                node.object.traverse(o => {{
                    if (!o.isMesh) return;
                    const materials = Array.isArray(o.material)
                        ? o.geometry.groups.map(g => o.material[g.materialIndex])
                        : [o.material];
                    for (const m of materials) {{ parts++; if (!(m && m.isMaterial)) bad++; }}
                }});
                return [parts, bad];
            }})()"""
        )
        return int(parts), int(bad)

    def wait_for_meshes(self, path: str, count: int, timeout: float = 30.0) -> int:
        deadline = time.monotonic() + timeout
        found = -1
        while time.monotonic() < deadline:
            found = self.mesh_count(path)
            if found >= count:
                return found
            time.sleep(0.1)
        raise TimeoutError(f"{found} meshes under {path} after {timeout} s, wanted {count}")

    def seek(self, t: float) -> None:
        """Pause the animation (starting it if needed so seek applies) and go to ``t`` [s]."""
        self.evaluate(
            f"viewer.animator.play(); viewer.animator.pause(); viewer.animator.seek({t})"
        )

    def set_visible(self, path: str, visible: bool) -> None:
        names = json.dumps(path.strip("/").split("/"))
        self.evaluate(
            f"viewer.scene_tree.find({names}).set_property('visible', {json.dumps(visible)});"
            "viewer.set_dirty()"
        )

    def screenshot(self) -> np.ndarray:
        """RGB pixels, shape (300, 400, 3), after two animation frames have rendered."""
        from PIL import Image

        self.send("Page.bringToFront")  # background tabs get no animation frames
        self.evaluate("new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")
        png = base64.b64decode(self.send("Page.captureScreenshot", {"format": "png"})["data"])
        return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))

    def requested_urls(self) -> list[str]:
        return [
            event["params"]["request"]["url"]
            for event in self.browser.events
            if event.get("sessionId") == self.session
            and event.get("method") == "Network.requestWillBeSent"
        ]


def changed_pixels(a: np.ndarray, b: np.ndarray) -> int:
    return int(np.count_nonzero(np.any(a != b, axis=-1)))


@pytest.fixture(scope="module")
def chromium() -> Iterator[Chromium]:
    if not os.access(CHROMIUM, os.X_OK):
        pytest.skip("needs Debian's chromium: apt-get install chromium")
    pytest.importorskip("websocket", reason="needs pip install websocket-client")
    browser = Chromium()
    try:
        yield browser
    finally:
        browser.close()


def assert_robot_drawn_and_moving(page: Page, robot_path: str, geometry_count: int) -> None:
    """The robot's meshes load, two animation times differ, and hiding it shows."""
    page.wait_for_meshes(robot_path, geometry_count)
    page.seek(0.5)
    early = page.screenshot()
    page.seek(1.8)
    late = page.screenshot()
    page.set_visible(robot_path, False)
    hidden = page.screenshot()
    assert changed_pixels(early, late) > MIN_CHANGED_PIXELS, "the robot did not move"
    assert changed_pixels(early, hidden) > MIN_CHANGED_PIXELS, "the robot is not drawn"
    assert changed_pixels(late, hidden) > MIN_CHANGED_PIXELS, "the robot is not drawn"


# --------------------------------------------------------------------------- motion


def view_angles_deg(
    model: pin.Model, visual_model: pin.GeometryModel, configurations: np.ndarray, camera
) -> np.ndarray:
    """Angle [deg] from the line of sight of a camera at ``camera`` aimed at the origin
    to the far edge of every visual geometry's bounding sphere, at every configuration
    (computed here from Pinocchio's geometry placements, not by lagbang)."""
    data, geometry_data = model.createData(), visual_model.createData()
    axis = -np.asarray(camera) / np.linalg.norm(camera)
    angles = []
    for q in configurations:
        pin.forwardKinematics(model, data, q)
        pin.updateGeometryPlacements(model, data, visual_model, geometry_data)
        for geometry, placement in zip(visual_model.geometryObjects, geometry_data.oMg):
            shape = geometry.geometry
            shape.computeLocalAABB()
            ray = placement.act(np.array(shape.aabb_center)) - camera
            distance = np.linalg.norm(ray)
            centre = np.arccos(min(1.0, ray @ axis / distance))
            angles.append(np.degrees(centre + np.arcsin(min(1.0, shape.aabb_radius / distance))))
    return np.array(angles)


def test_framing_camera_holds_the_whole_ur5_motion_and_no_more(ur5, motion):
    model, visual_model = ur5
    camera = framing_camera(model, motion[1], visual_model, fill=0.8)
    angles = view_angles_deg(model, visual_model, motion[1], camera)
    # every mesh's bounding sphere within 80 % of half the field of view, the widest
    # at it: not from afar (the motion's 21 configurations are all sampled)
    np.testing.assert_allclose(angles.max(), 0.8 * FIELD_OF_VIEW_DEG / 2, atol=1e-6)


def test_framing_camera_sees_a_planar_motion_square_on():
    """The thesis's double pendulum moves in the plane normal to its joint axis: the
    default camera (along +x) saw it edge-on, as a line; the framing camera looks
    along the normal, tilted a quarter of the way to the three-quarter view."""
    from lagbang import Robot

    robot = Robot.from_urdf(Path(__file__).parents[1] / "robots" / "double_pendulum.urdf")
    model = robot.model
    q = np.array([[0.0, 0.0], [-1.0, 2.0], [0.5, -0.5]])
    camera = framing_camera(model, q, robot.visual_model)
    data = model.createData()
    pin.computeJointJacobians(model, data, q[0])
    normal = pin.getJointJacobian(model, data, 1, pin.WORLD)[3:, 0]  # joint 1's axis
    tilt = np.degrees(np.arccos(abs(camera @ normal) / np.linalg.norm(camera)))
    assert tilt < 25.0
    assert view_angles_deg(model, robot.visual_model, q, camera).max() <= FIELD_OF_VIEW_DEG / 2


def test_framing_camera_rejects_a_fill_outside_the_view_and_a_bad_distance(ur5, motion):
    for fill in (0.0, 1.5, float("nan")):
        with pytest.raises(InvalidInputError, match="fill"):
            framing_camera(ur5[0], motion[1], fill=fill)
    for distance in (0.0, -1.0, float("inf")):
        with pytest.raises(InvalidInputError, match="min_distance"):
            framing_camera(ur5[0], motion[1], min_distance=distance)


def test_check_motion_rejects_wrong_shapes_and_order(ur5):
    model, _ = ur5
    with pytest.raises(InvalidInputError, match="configurations"):
        check_motion(model, [0.0, 1.0], np.zeros((2, model.nq + 1)))
    with pytest.raises(InvalidInputError, match="strictly increasing"):
        check_motion(model, [0.0, 0.0], np.zeros((2, model.nq)))
    with pytest.raises(InvalidInputError, match="NaN"):
        check_motion(model, [0.0, np.nan], np.zeros((2, model.nq)))


def test_resample_keeps_end_points_and_interpolates(ur5):
    model, _ = ur5
    times = np.array([1.0, 2.0])
    configurations = np.array([np.zeros(model.nq), np.ones(model.nq)])
    frame_times, frames = resample(model, times, configurations, fps=10.0)
    np.testing.assert_allclose(frame_times, np.linspace(1.0, 2.0, 11), atol=1e-12)
    np.testing.assert_allclose(frames[:, 0], np.linspace(0.0, 1.0, 11), atol=1e-12)


# --------------------------------------------------------------------------- server


def test_server_stops_on_exit_and_on_exception():
    with MeshcatServer() as server:
        pid = server.pid
        assert server.web_url.startswith("http://127.0.0.1:")
        assert server.zmq_url.startswith("tcp://127.0.0.1:")
    assert not alive(pid)
    with pytest.raises(RuntimeError, match="boom"), MeshcatServer() as server:
        pid = server.pid
        raise RuntimeError("boom")
    assert not alive(pid)
    with pytest.raises(MeshcatServerError, match="not running"):
        server.visualizer()


def non_loopback_addresses() -> list[str]:
    """IPv4 and IPv6 addresses of this machine's interfaces, loopback excluded."""
    output = subprocess.run(
        ["ip", "-o", "addr", "show"], capture_output=True, text=True, check=True
    ).stdout
    addresses = []
    for line in output.splitlines():
        fields = line.split()
        family, address, interface = fields[2], fields[3].split("/")[0], fields[1]
        if family not in ("inet", "inet6") or address in ("127.0.0.1", "::1"):
            continue
        if address.startswith("127."):
            continue
        addresses.append(f"{address}%{interface}" if address.startswith("fe80") else address)
    return addresses


def listening_addresses(port: int) -> set[str]:
    """Local addresses of the TCP sockets listening on ``port`` (from /proc/net/tcp*)."""
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            address, local_port = local.split(":")
            if state == "0A" and int(local_port, 16) == port:
                found.add(address)
    return found


@pytest.mark.skipif(shutil.which("ip") is None, reason="needs iproute2's ip")
def test_server_is_reachable_on_loopback_only():
    with MeshcatServer() as server:
        ports = [
            int(server.web_url.split(":")[2].split("/")[0]),
            int(server.zmq_url.split(":")[2]),
        ]
        for port in ports:
            assert listening_addresses(port) == {"0100007F"}, "not bound to 127.0.0.1 only"
            with socket.create_connection(("127.0.0.1", port), timeout=2):
                pass
            for address in non_loopback_addresses():
                with pytest.raises(ConnectionRefusedError):
                    socket.create_connection((address, port), timeout=2).close()


def test_play_once_leaves_no_process(ur5, motion):
    before = children(os.getpid())
    server_pids: set[int] = set()
    urls: list[str] = []

    def on_ready(url: str) -> None:
        urls.append(url)
        server_pids.update(children(os.getpid()) - before)

    play(*ur5, *motion, loop=False, speed=8.0, on_ready=on_ready)
    assert urls and urls[0].startswith("http://127.0.0.1:")
    assert server_pids, "play() started no server"
    assert not wait_until_gone(server_pids)


def test_keyboard_interrupt_stops_playback_and_server(ur5, motion):
    before = children(os.getpid())
    server_pids: set[int] = set()

    def on_ready(url: str) -> None:
        server_pids.update(children(os.getpid()) - before)
        threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGINT)).start()

    with pytest.raises(KeyboardInterrupt):
        play(*ur5, *motion, loop=True, on_ready=on_ready)
    assert server_pids
    assert not wait_until_gone(server_pids)


PLAYBACK_SCRIPT = textwrap.dedent(
    """
    import sys
    sys.path.insert(0, {tests!r})
    from test_playback import load_ur5, ur5_motion
    from lagbang.playback import play

    play(*load_ur5(), *ur5_motion(), loop=True, on_ready=lambda url: print(url, flush=True))
    """
)


@pytest.mark.slow
def test_signals_to_playback_processes_leave_no_server():
    """SIGTERM, SIGINT (Ctrl-C) and SIGKILL to a process in play(): its server dies too.

    The processes turn DeprecationWarning into errors: importing lagbang.playback must
    not leak meshcat's.
    """
    script = PLAYBACK_SCRIPT.format(tests=str(Path(__file__).parent))
    signals = (signal.SIGTERM, signal.SIGINT, signal.SIGKILL)
    processes = [
        subprocess.Popen(
            [sys.executable, "-W", "error::DeprecationWarning", "-c", script],
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
        )
        for _ in signals
    ]
    try:
        for sig, process in zip(signals, processes, strict=True):
            url = process.stdout.readline()
            assert url.startswith("http://127.0.0.1:"), "playback did not start (warning?)"
            server_pids = children(process.pid)
            assert server_pids
            process.send_signal(sig)
            assert process.wait(timeout=15) == -sig, f"after {sig.name}"
            assert not wait_until_gone(server_pids), f"server left after {sig.name}"
    finally:
        for process in processes:
            if process.poll() is None:
                process.kill()
                process.wait()


# --------------------------------------------------------------------------- HTML export


def test_write_html_replaces_atomically(tmp_path, ur5, motion):
    target = tmp_path / "motion.html"
    target.write_text("old")
    assert write_html(target, *ur5, *motion) == target
    page = target.read_text()
    assert "MeshCat.Viewer" in page and "<script src" not in page
    assert [p.name for p in tmp_path.iterdir()] == ["motion.html"]
    umask = os.umask(0)
    os.umask(umask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~umask
    with pytest.raises(InvalidInputError, match="does not exist"):
        write_html(tmp_path / "missing" / "motion.html", *ur5, *motion)


@pytest.fixture(scope="module")
def browser_pages(chromium, ur5, motion, tmp_path_factory) -> Iterator[dict[str, Any]]:
    """The exported HTML and the live server's page, opened together so that they load
    in parallel (parsing UR5's DAE meshes takes the browser seconds)."""
    exported = write_html(tmp_path_factory.mktemp("html") / "ur5.html", *ur5, *motion)
    with MeshcatServer() as server:
        scene = RobotScene(server.visualizer(), *ur5)
        scene.display(motion[1][0])
        scene.set_animation(*motion, play=False)
        yield {
            "html": chromium.open(exported.as_uri()),
            "live": chromium.open(server.web_url),
            "live_path": scene.path,
        }


@pytest.mark.browser
@pytest.mark.slow
def test_exported_html_draws_and_moves_robot_offline(browser_pages, ur5):
    page = browser_pages["html"]
    assert_robot_drawn_and_moving(page, "/meshcat/robot", ur5[1].ngeoms)
    assert page.evaluate("viewer.animator.duration") == pytest.approx(2.0)
    foreign = [
        url
        for url in page.requested_urls()
        if not url.startswith(("file:", "data:", "blob:", "about:"))
    ]
    assert not foreign, f"the page fetched from the network: {foreign}"


@pytest.mark.browser
@pytest.mark.slow
def test_every_part_of_the_ur5_dae_meshes_has_a_drawable_material(browser_pages, ur5):
    page = browser_pages["html"]
    page.wait_for_meshes("/meshcat/robot", ur5[1].ngeoms)
    # one part per triangle set of the DAE files (tests/test_collada.py splits them)
    sets = sum(Path(g.meshPath).read_text().count("<triangles ") for g in ur5[1].geometryObjects)
    assert page.undrawable_parts("/meshcat/robot") == (sets, 0)


@pytest.mark.browser
@pytest.mark.slow
def test_live_server_page_draws_and_moves_robot(browser_pages, ur5):
    page = browser_pages["live"]
    assert_robot_drawn_and_moving(page, browser_pages["live_path"], ur5[1].ngeoms)
