"""virtual_camera: renders /rig/world/state (HybridState) into /camera/image_raw (mono8).

With `reset_services` it first runs the start-up sequence of leaf_lab/rig/start_sequence.py.

A frame is rendered whenever the world's time has advanced by 1/fps since the last frame, from
that world state, and stamped with the state's stamp (so frames follow world time at any sim
speed). On the first state it writes the calibration + initial marker pixels to
`calibration_file` (YAML) and logs them, to configure the tracker identically.

Cost (docs/rig.md): world states arrive raw; the stamp is read from the CDR bytes, and of those
that become frames only the fields drawn (rig/state_cdr.py), no message object; a frame is
rendered only when something subscribes to the images, by clearing what the last frame drew
rather than repainting the scene (FrameRenderer reuse), and published as CDR bytes
(rig/image_out.py), not as an Image message.
"""

from __future__ import annotations

import math
import struct
from pathlib import Path

import yaml
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import Image
from std_srvs.srv import Trigger

from leaf_common import topics
from leaf_common.node import qos
from leaf_common.node.main import run_node
from leaf_common.node.params import declare_params
from leaf_common.node.spec import Param, ParamTable
from leaf_interfaces.msg import HybridState
from leaf_lab.rig.camera_render import (
    DEFAULT_GEOMETRY,
    LEAVES,
    Calibration,
    CameraRenderer,
    LeafGeometry,
    LeafPose,
    RenderSettings,
    calibration_document,
    reach_view,
)
from leaf_lab.rig.errors import RigError
from leaf_lab.rig.image_out import ImageSerializer
from leaf_lab.rig.start_sequence import AWAIT_SUBSCRIBER, IDLE, StartSequence
from leaf_lab.rig.state_cdr import CameraState, read_camera_state
from leaf_lab.rig.state_spacing import StateSpacing
from leaf_tracking.dds_profile import use_large_frame_profile
from leaf_tracking.synthetic import compile_kernels, render_on_one_thread

FLOATS = {  # name: (default, low, high, description)
    "fps": (200.0, 1.0, 2000.0, "frame rate in world time [frames/s]"),
    # 0 = from the leaves' reach (camera_render.reach_view): every marker stays in the frame
    # wherever the leaves go, a flipping artificial leaf included (docs/rig.md)
    "mm_per_px": (
        0.0,
        0.0,
        10.0,
        "calibration scale [mm/px]; 0 = the view from the leaves' "
        "reach (origin_u_px/origin_v_px then ignored)",
    ),
    "origin_u_px": (30.0, -10000.0, 10000.0, "column of the petiole joint O [px]"),
    "origin_v_px": (130.0, -10000.0, 10000.0, "row of the petiole joint O [px] (y up)"),
    "marker_radius_px": (4.0, 1.0, 50.0, "marker radius [px]"),
    "noise_std": (2.0, 0.0, 100.0, "Gaussian pixel noise [grey levels]"),
    "flicker": (0.03, 0.0, 1.0, "brightness flicker, uniform +-flicker per frame [-]"),
    "occlusion_prob": (0.0, 0.0, 1.0, "probability per frame that one random marker is hidden"),
    # at 100 fps the tips move up to 30 px per frame in the start transient (wind on at t = 0):
    # a constant-velocity prediction misses by 9 px, by 28 px after one dropped frame; the
    # tracker's default box (2 radii = 8 px, made for 900 fps) then loses them, and lost
    # markers re-acquired together can swap (docs/rig.md)
    "tracker_search_px": (
        40.0,
        0.0,
        500.0,
        "search box half-size written into the tracker "
        "config (tracking.search_px) [px]; 0 = the tracker's default",
    ),
    "reset_grid_s": (
        0.0,
        0.0,
        60.0,
        "with reset_services: call them just after a multiple of "
        "this period of the clock, for sims whose reset_grid_s is the same (their "
        "model time then restarts at that multiple: one t0); 0 = call at once [s]",
    ),
}
for _leaf in ("natural", "artificial"):
    for _f, _d in (
        ("petiole_chord_m", "lP, joint O to petiole end P"),
        ("lever_m", "l, P to lamina centre C"),
        ("lamina_length_m", "P to lamina tip"),
    ):
        FLOATS[f"{_leaf}_{_f}"] = (
            getattr(DEFAULT_GEOMETRY[_leaf], _f),
            0.001,
            0.999,
            f"{_leaf} leaf {_d} [m]",
        )
# square: the reach box is (R_A + R_N) wide and high; 560 x 560 has the pixels of 640 x 480
INTS = {
    "width": (560, 16, 8192, "image width [px]"),
    "height": (560, 16, 8192, "image height [px]"),
    "seed": (0, 0, 2**31 - 1, "random seed of noise, flicker and occlusion"),
}
STRINGS = {
    "polarity": ("bright", "bright markers on a dark scene or 'dark' on bright"),
    "calibration_file": (
        "",
        "tracker config YAML (leaf_tracking format: calibration + "
        "initial marker pixels) written on the first frame ('' = "
        "only logged)",
    ),
    "frame_id": ("virtual_camera", "header.frame_id of the frames"),
    "start_when_subscribed_by": (
        "tracker_node",
        "with reset_services: node whose subscription to /camera/image_raw starts the run",
    ),
}
AFTER_HELP = (
    "with reset_services: NODE@/topic entries that must also be subscribed before the "
    "run starts, e.g. [compare_node@/model/state] (a comparison or a recorder that "
    "subscribes late misses the start); [] = only start_when_subscribed_by"
)
RESET_HELP = (
    "std_srvs/Trigger services reset at start-up, e.g. [/world/reset, /model/reset] "
    "(leaf_lab/rig/start_sequence.py); [] = publish from the first state on"
)

# Everything but the start-up sequence may change while running: the renderer is rebuilt.
PARAMS = {
    name: Param(float(d), desc, lo, hi, dynamic=True) for name, (d, lo, hi, desc) in FLOATS.items()
}
PARAMS.update(
    {name: Param(d, desc, lo, hi, dynamic=True) for name, (d, lo, hi, desc) in INTS.items()}
)
PARAMS.update({name: Param(d, desc, dynamic=True) for name, (d, desc) in STRINGS.items()})
PARAMS["polarity"] = Param(
    "bright", STRINGS["polarity"][1], choices=("bright", "dark"), dynamic=True
)
PARAMS["reset_services"] = Param([], RESET_HELP, kind="str[]")
PARAMS["start_after_subscribers"] = Param([], AFTER_HELP, kind="str[]")
TABLE = ParamTable("virtual_camera", PARAMS)
_STAMP = struct.Struct("<iI")


def _entries(values: list[str]) -> list[str]:
    return [e for e in values if e]  # [''] from older launch files means none


def renderer_from(v: dict) -> CameraRenderer:
    """The renderer the parameter values describe; RigError if they are invalid."""
    for e in _entries(v["start_after_subscribers"]):
        node, _, topic = e.partition("@")
        if not node or not topic.startswith("/"):
            raise RigError(
                f"start_after_subscribers entry {e!r}: expected NODE@/topic, "
                "e.g. compare_node@/model/state"
            )
    geometry = {
        leaf: LeafGeometry(
            v[f"{leaf}_petiole_chord_m"], v[f"{leaf}_lever_m"], v[f"{leaf}_lamina_length_m"]
        )
        for leaf in ("natural", "artificial")
    }
    settings = RenderSettings(
        width=v["width"],
        height=v["height"],
        marker_radius_px=v["marker_radius_px"],
        polarity=v["polarity"],
        noise_std=v["noise_std"],
        flicker=v["flicker"],
        occlusion_prob=v["occlusion_prob"],
        seed=v["seed"],
    )
    if v["mm_per_px"] > 0:
        calib = Calibration(v["mm_per_px"], v["origin_u_px"], v["origin_v_px"])
    else:
        calib = reach_view(geometry, v["width"], v["height"])
    return CameraRenderer(calib, settings, geometry, reuse=True)


def _check_renderer(values: dict) -> None:
    renderer_from(values)


class VirtualCamera(Node):
    def __init__(self) -> None:
        super().__init__("virtual_camera")
        self.p = declare_params(self, TABLE, validate=_check_renderer, on_change=self._apply)
        self._after = _entries(self.p["start_after_subscribers"])
        services = _entries(self.p["reset_services"])
        self._reset_clients = [self.create_client(Trigger, s) for s in services]
        self.sequence = StartSequence(enabled=bool(services))
        self._outside: set[str] = set()  # markers already reported outside the frame
        self._ignore_before_ns = -math.inf
        self.renderer = renderer_from(self.p.values)
        self._next_t = -math.inf
        self._spacing = StateSpacing()
        self._calibration_written = False
        self.frames = 0
        self.unwatched = 0  # frames due while nothing subscribed to the images (not rendered)
        self._image = self._serializer()
        self._pub = self.create_publisher(Image, topics.CAMERA_IMAGE, qos.IMAGE_PUBLISH)
        self.create_subscription(
            HybridState, topics.RIG_WORLD_STATE, self._on_raw_state, qos.FOLLOW_INPUT, raw=True
        )

    def _serializer(self) -> ImageSerializer:
        s = self.renderer.s
        return ImageSerializer(s.width, s.height, self.p["frame_id"])

    def _apply(self, changes: dict) -> None:
        """After a set was accepted (post-set): a new renderer, a new calibration next frame."""
        self.renderer = renderer_from(self.p.values)
        self._image = self._serializer()
        self._calibration_written = False

    def _on_raw_state(self, raw: bytes) -> None:
        # 500 Hz of states for 100 frames/s: the stamp decides, from the bytes (XCDR1: the
        # 4-byte encapsulation, then header.stamp sec int32, nanosec uint32), whether this one
        # is needed at all; only those are turned into messages
        if len(raw) >= 12 and raw[1] == 1:  # little endian, as rmw_fastrtps writes it
            sec, nanosec = _STAMP.unpack_from(raw, 4)
            t = sec * 1_000_000_000 + nanosec
            if t < self._ignore_before_ns or t < self._next_t:
                return
            try:  # the fields drawn, from the bytes: no message object (rig/state_cdr.py)
                state = read_camera_state(raw)
            except RigError as e:
                self.get_logger().warning(f"world state skipped: {e}", throttle_duration_sec=5.0)
                return
            self._on_camera_state(state)
            return
        self._on_state(deserialize_message(raw, HybridState))

    def _on_state(self, msg: HybridState) -> None:
        """A deserialized world state (bytes the raw reader does not take)."""
        stamp = msg.header.stamp
        t = stamp.sec * 1_000_000_000 + stamp.nanosec
        self._on_camera_state(CameraState(t, msg.t_model_s, msg.natural, msg.artificial))

    def _on_camera_state(self, msg: CameraState) -> None:
        # integer nanoseconds: a frame period never drifts by float round-off
        t = msg.stamp_ns
        if t < self._ignore_before_ns:
            return  # a reset is pending, or this state is from the run before the reset
        if t < self._next_t:
            return
        period = round(1e9 / self.p["fps"])
        # next frame one period later; after a pause or a world reset start again from t
        self._next_t = t + period if t - self._next_t > period else self._next_t + period
        try:  # the leaves as the camera sees them: angles, and a flexible lamina's shape
            angles = {leaf: LeafPose.of(getattr(msg, leaf), leaf) for leaf in LEAVES}
        except RigError as e:
            self.get_logger().warning(f"frame skipped: {e}", throttle_duration_sec=5.0)
            return
        if self.sequence.phase in (IDLE, AWAIT_SUBSCRIBER) and not all(
            c.service_is_ready() for c in self._reset_clients
        ):
            return  # wait until every reset service is discovered
        reset, write, publish = self.sequence.on_state(msg.t_model_s, self._subscribed)
        if reset:
            self._reset_world()
        if write or (publish and not self._calibration_written):
            self._write_calibration(angles)
        if not publish:
            self._next_t = -math.inf
            return
        sparse = self._spacing.frame(t, round(1e9 / self.p["fps"]))
        if sparse:
            self.get_logger().warning(sparse)
        self._publish(t, angles)

    def _publish(self, stamp_ns: int, angles) -> None:
        scene = self.renderer.scene_px(angles)  # once: the warning and the frame share it
        self._warn_outside(scene[0])
        if self._pub.get_subscription_count() == 0:
            self.unwatched += 1  # nobody would receive it: not drawn
            return
        frame, _ = self.renderer.render(angles, scene)
        sec, nanosec = divmod(stamp_ns, 1_000_000_000)
        self._pub.publish(self._image.serialize(sec, nanosec, frame))
        self.frames += 1

    def _warn_outside(self, markers_px) -> None:
        """Log once per marker that leaves the frame (the tracker cannot follow it there)."""
        s, r = self.renderer.s, self.renderer.s.marker_radius_px
        for name, (u, v) in markers_px.items():
            if name not in self._outside and not (r <= u < s.width - r and r <= v < s.height - r):
                self._outside.add(name)
                self.get_logger().warn(
                    f"marker {name} at ({u:.0f}, {v:.0f}) px is outside the "
                    f"{s.width}x{s.height} frame: widen the view (mm_per_px, origin_u_px, "
                    "origin_v_px, width, height)"
                )

    def _subscribed(self) -> bool:
        who = self.p["start_when_subscribed_by"]
        wanted = [(who, topics.CAMERA_IMAGE)] + [tuple(e.split("@", 1)) for e in self._after]
        return all(
            any(
                not node or info.node_name == node
                for info in self.get_subscriptions_info_by_topic(topic)
            )
            for node, topic in wanted
        )

    def _reset_world(self) -> None:
        self._spacing.reset()
        grid = self.p["reset_grid_s"]
        if grid <= 0:
            self._call_resets()
            return
        # 5 % of a period after a grid point, so that every reset lands in that same period
        now = self.get_clock().now().nanoseconds * 1e-9
        delay = (0.05 * grid - now % grid) % grid
        timer = None
        self._ignore_before_ns = math.inf  # until the resets are called

        def once() -> None:
            timer.cancel()
            self.destroy_timer(timer)
            self._call_resets()

        timer = self.create_timer(max(delay, 1e-3), once)

    def _call_resets(self) -> None:
        if self._ignore_before_ns == math.inf:
            # on the grid: the sims restart model time at the next grid point (they round up as
            # this does); every state stamped before it is from the old run, even one with a
            # small t_model_s (a world started just before the reset)
            now = self.get_clock().now().nanoseconds
            g = round(self.p["reset_grid_s"] * 1e9)
            self._ignore_before_ns = now + (-now) % g
        for cli in self._reset_clients:
            cli.call_async(Trigger.Request())
        self.get_logger().info(
            f"start-up: reset {[c.srv_name for c in self._reset_clients]} ({self.sequence.phase})"
        )

    def _write_calibration(self, angles) -> None:
        r = self.renderer
        doc = calibration_document(
            r.calib, r.s, r.markers_px(angles), self.p["fps"], self.p["tracker_search_px"]
        )
        text = yaml.safe_dump(doc, sort_keys=False)
        path = self.p["calibration_file"]
        if path:
            Path(path).parent.mkdir(parents=True, exist_ok=True)
            # atomically: the tracker polls for this file and read a half-written (empty) one
            # on a loaded machine ("expected a mapping at the top level, got NoneType")
            tmp = Path(path).with_name(Path(path).name + ".tmp")
            tmp.write_text(text)
            tmp.replace(path)
            self.get_logger().info(f"calibration written to {path}")
        self.get_logger().info(
            f"camera {r.s.width}x{r.s.height} mono8; leaves {r.geometry}; tracker config "
            f"(leaf_tracking YAML):\n{text}"
        )
        self._calibration_written = True


def main(args=None) -> None:
    # the image nodes' Fast DDS profile (16 MB shared-memory segment), as leaf_tracking's
    # camera_node: with Fast DDS's 512 kB a 300 kB frame is the only one in flight, and the
    # publishing side paid for that (~30 % of this node's samples in Publisher.publish)
    use_large_frame_profile()  # before rclpy.init: the participant takes it at creation
    # OpenCV's worker threads spin after each parallel call (the frame's addWeighted): at 100
    # frames/s that busy-wait cost ~1 ms of CPU per frame, more than the frame's own work
    # (bench/e2e_parts.py camera_threads); one thread does the same work without it
    render_on_one_thread()
    compile_kernels()  # the markers' compiled loops, before the first frame
    raise SystemExit(run_node(VirtualCamera, args, name="virtual_camera", errors=(RigError,)))


if __name__ == "__main__":
    main()
