"""tracker_node: tracks the markers of /camera/image_raw (or of a video file / image folder) and
publishes /tracking/markers, /tracking/leaves, /tracking/joint_states (display only, at
joint_states_rate_hz), /tracking/debug_image (on request) and /diagnostics. Frames it cannot use
become diagnostics, never a crash.

Live intake at 900 fps (docs/tracking.md, "Live at 900 fps"): a raw subscription parsed in place
(image_cdr), a queue of image_queue_depth frames, the EventsExecutor, the result messages
published as CDR bytes filled from templates (ros_convert), and the Fast DDS profile with a
large shared-memory segment (dds_profile)."""

from __future__ import annotations

import threading
import time
from dataclasses import replace

from builtin_interfaces.msg import Time
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.serialization import serialize_message
from sensor_msgs.msg import Image, JointState

from leaf_common import topics
from leaf_common.node import qos
from leaf_common.node.diagnostics import Diagnostics
from leaf_common.node.main import run_node
from leaf_common.node.params import declare_params
from leaf_interfaces.msg import TrackedLeaves, TrackedMarkers

from . import ros_convert as rc
from .config import TrackerConfig, load_config, parse_marker_arg
from .dds_profile import use_large_frame_profile
from .errors import TrackingError
from .frames import to_gray
from .image_cdr import parse_image
from .image_msgs import array_to_image, image_to_array
from .node_params import TRACKER
from .pacing import FramePacer
from .preview import annotate
from .session import TrackingSession
from .sources import open_source, prefetch
from .tracker import warm_up


class TrackerNode(Node):
    def __init__(self) -> None:
        super().__init__("tracker_node")
        self.p = declare_params(self, TRACKER)
        self._lock = threading.Lock()
        self._session: TrackingSession | None = None
        self._cfg = self._load_config()
        warm_up(self._cfg)  # before subscribing: the first frames must not wait for it
        self._stats = {"frames": 0, "unsupported": 0, "errors": 0, "last_error": ""}
        self._t_last, self._n_last = time.monotonic(), 0
        # live intake only: frames that come faster than they are tracked are skipped evenly
        self._pacer = FramePacer(self.p["pacing_headroom"]) if self.p["pacing"] else None
        self._wall_s = time.perf_counter  # the cost clock (a test injects a slow tracker)
        self._pub_m = self.create_publisher(TrackedMarkers, topics.TRACKING_MARKERS, qos.STATE)
        self._pub_l = self.create_publisher(TrackedLeaves, topics.TRACKING_LEAVES, qos.STATE)
        self._pub_j = self.create_publisher(JointState, topics.TRACKING_JOINT_STATES, qos.STATE)
        self._pub_d = self.create_publisher(Image, topics.TRACKING_DEBUG_IMAGE, qos.DEBUG_IMAGE)
        self._diag = Diagnostics(self, "camera")
        self._last_result = None
        self._msgs = rc.ResultSerializer(self._cfg.names, serialize_message)
        self.create_timer(self.p["diagnostics_period_s"], self._diagnose)
        self._thread = None
        self._stop = threading.Event()
        self._finished_at: float | None = None  # source done (monotonic time)
        self.create_timer(0.1, self._exit_when_finished)
        if self.p["source"]:
            self._thread = threading.Thread(target=self._read_source, daemon=True)
            self._thread.start()
        else:
            self.create_subscription(
                Image,
                topics.CAMERA_IMAGE,
                self._on_image,
                qos.sensor_input(self.p["image_queue_depth"]),
                raw=True,
            )

    def on_shutdown(self) -> None:
        """End the source thread before the context goes (a daemon thread killed inside a
        publish aborts the process)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(5.0)

    def _load_config(self) -> TrackerConfig:
        if self.p["config"]:
            self._wait_for_file(self.p["config"], self.p["wait_for_config_s"])
            cfg = load_config(self.p["config"])
        else:
            marks = [
                parse_marker_arg(m, self.p["radius_px"], self.p["polarity"])
                for m in self.p["markers"]
                if m
            ]
            cfg = TrackerConfig(tuple(marks))  # raises 'no markers configured' when empty
        fps = self.p["fps"] or cfg.fps
        if not fps:
            raise TrackingError(
                "the true frame rate is unknown: set the "
                "parameter fps (e.g. 900.0) or fps: in the config"
            )
        params = cfg.params
        if self.p["min_snr"] > 0:
            params = replace(params, min_snr=self.p["min_snr"])  # validated by TrackingParams
        return TrackerConfig(cfg.markers, cfg.calibration, params, fps)

    def _wait_for_file(self, path: str, timeout_s: float) -> None:
        from pathlib import Path

        deadline = time.monotonic() + timeout_s
        if timeout_s > 0 and not Path(path).exists():
            self.get_logger().info(f"waiting up to {timeout_s:g} s for the config {path}")
        while not Path(path).exists() and time.monotonic() < deadline:
            time.sleep(0.1)

    def _on_image(self, raw: bytes) -> None:
        """A raw (serialized) sensor_msgs/Image: parsed in place, no message object."""
        try:
            img = parse_image(raw)
            frame, order = image_to_array(img)
        except TrackingError as e:
            self._fail(e, unsupported=True)
            return
        t_s = img.sec + 1e-9 * img.nanosec
        pacer = self._pacer
        if pacer is not None and not pacer.offer(t_s):
            return  # skipped: counted by the pacer, and as dropped by the session's stamps
        t0 = self._wall_s()
        self._process(frame, order, (img.sec, img.nanosec, img.frame_id), None, t_s)
        if pacer is not None:
            pacer.tracked(self._wall_s() - t0)

    def _read_source(self) -> None:
        try:
            src = open_source(self.p["source"])
        except TrackingError as e:
            self._fail(e)
            return
        period = 1.0 / self._cfg.fps
        # A file replay can be over before a recorder started alongside has discovered us.
        deadline = time.monotonic() + self.p["wait_for_subscribers_s"]
        while (
            self._pub_m.get_subscription_count() == 0
            and time.monotonic() < deadline
            and not self._stop.is_set()
        ):
            time.sleep(0.05)
        t0_wall, t0 = time.monotonic(), self.get_clock().now()
        while True:
            span = self._replay(src, period, t0_wall, t0)
            if span is None:
                return
            if not self.p["loop"] or span == 0:
                break
            # the next pass: stamps go on where this one ended, a fresh first-frame search
            t0_wall += span * period
            t0 += Duration(nanoseconds=int(span * period * 1e9))
            with self._lock:
                self._session = None
        self.get_logger().info(
            f"source {self.p['source']} finished after {self._stats['frames']} frames; exiting"
        )
        self._stats["last_error"] = "source finished"
        self._finished_at = time.monotonic()

    def _exit_when_finished(self) -> None:
        # 0.5 s after the last frame, so that subscribers still receive it
        if self._finished_at is not None and time.monotonic() - self._finished_at > 0.5:
            raise SystemExit(0)

    def _replay(self, src, period, t0_wall, t0) -> int | None:
        """One pass over the source: the frames it spanned (first to last index), None when
        stopped."""
        first = last = None
        for fr in prefetch(src):
            if self._stop.is_set():
                return None
            first = fr.index if first is None else first
            last = fr.index
            if self.p["realtime"]:
                delay = t0_wall + fr.index * period - time.monotonic()
                if delay > 0 and self._stop.wait(delay):
                    return None
            stamp = (t0 + Duration(nanoseconds=int(fr.index * period * 1e9))).to_msg()
            header = (stamp.sec, stamp.nanosec, self.p["frame_id"])
            self._process(
                fr.image, "bgr", header, fr.index if fr.counter is None else fr.counter, None
            )
        return 0 if first is None else last + 1 - first

    def _process(self, frame, order, header, counter, t_s) -> None:
        with self._lock:
            try:
                if self._session is None:
                    self._session = TrackingSession(self._cfg)
                gray = to_gray(frame, order)
                r = self._session.process(gray, counter=counter, t_s=t_s)
            except TrackingError as e:
                self._session = None  # start again (first-frame search) on the next frame
                self._fail(e)
                return
            self._stats["frames"] += 1
            self._last_result = r
            try:
                self._publish(r, gray, header)
            except Exception:
                if not self._stop.is_set():
                    raise  # else shutting down: the source thread's publishers are going

    def _publish(self, r, gray, header) -> None:
        """header: (stamp sec, stamp nanosec, frame_id) of the frame."""
        msgs = self._msgs
        self._pub_m.publish(msgs.markers(r, *header))
        self._pub_l.publish(msgs.leaves(r, *header))
        rate = self.p["joint_states_rate_hz"]
        # display only (RViz): every round(fps / rate)-th frame by index, so that frames the
        # pacer skips do not change the rate
        if rate > 0 and r.frame_index % max(1, round(self._cfg.fps / rate)) == 0:
            self._pub_j.publish(msgs.joints(r, *header))
        if self.p["publish_debug_image"] and r.frame_index % self.p["debug_every_n"] == 0:
            radius = max(m.radius_px for m in self._cfg.markers)
            pic = annotate(gray, r.names, r.x_px, r.y_px, r.valid, radius)
            stamp = Time(sec=header[0], nanosec=header[1])
            self._pub_d.publish(array_to_image(pic, stamp, header[2]))

    def _fail(self, e: Exception, unsupported: bool = False) -> None:
        self._stats["unsupported" if unsupported else "errors"] += 1
        if str(e) != self._stats["last_error"]:
            self.get_logger().error(str(e))
        self._stats["last_error"] = str(e)

    def _diagnose(self) -> None:
        now, n = time.monotonic(), self._stats["frames"]
        fps = (n - self._n_last) / max(now - self._t_last, 1e-9)
        self._t_last, self._n_last = now, n
        r, s = self._last_result, self._session
        lost = [nm for i, nm in enumerate(r.names) if not r.valid[i]] if r else []
        dropped = s.dropped.total if s else 0
        pacer = self._pacer
        skipped = pacer.skipped if pacer else 0
        level, msg = "ok", f"tracking at {fps:.0f} fps"
        if self._stats["unsupported"] or self._stats["errors"]:
            level, msg = "error", self._stats["last_error"]
        elif lost or dropped:
            level, msg = "warn", f"lost: {', '.join(lost) or '-'}; dropped frames {dropped}"
            if skipped:
                msg += (
                    f" ({skipped} skipped evenly to keep up: tracking {pacer.keep:.0%} of the "
                    f"frames, longest run {pacer.longest_run})"
                )
        vals = {
            "fps": f"{fps:.1f}",
            "frames": n,
            "lost_markers": ",".join(lost),
            "dropped_frames": dropped,
            # of the dropped frames, those skipped here because they came faster than tracked
            "skipped_frames": skipped,
            "longest_skip_run": pacer.longest_run if pacer else 0,
            "keep_ratio": f"{pacer.keep:.3f}" if pacer else "1.000",
            "unsupported_frames": self._stats["unsupported"],
            "errors": self._stats["errors"],
            "last_error": self._stats["last_error"],
        }
        self._diag.publish(level, msg, vals)


def main(args=None) -> None:
    use_large_frame_profile()  # before rclpy.init: the participant takes it at creation
    raise SystemExit(
        run_node(
            TrackerNode,
            args,
            name="tracker_node",
            errors=(TrackingError,),
        )
    )


if __name__ == "__main__":
    main()
