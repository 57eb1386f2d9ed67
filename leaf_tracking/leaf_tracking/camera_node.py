"""camera_node: publishes a video file or image folder as sensor_msgs/Image on
/camera/image_raw at the camera's true rate (stamps k/fps apart from the start), as the camera
when a recorded test is replayed without a bag. mono8/mono16 frames stay mono, colour is bgr8."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from contextlib import closing

from builtin_interfaces.msg import Time
from rclpy.node import Node
from sensor_msgs.msg import Image

from leaf_common import topics
from leaf_common.node import qos
from leaf_common.node.diagnostics import Diagnostics
from leaf_common.node.main import run_node
from leaf_common.node.params import declare_params

from .dds_profile import use_large_frame_profile
from .errors import TrackingError
from .image_msgs import array_to_image
from .node_params import CAMERA
from .sources import open_source, prefetch


class CameraNode(Node):
    def __init__(self) -> None:
        super().__init__("camera_node")
        self.p = declare_params(self, CAMERA)
        if not self.p["source"]:
            raise TrackingError("set the parameter source (video file or folder)")
        self._src = open_source(self.p["source"])
        self._frames = self._preload(self.p["preload_mb"]) if self.p["preload_mb"] > 0 else None
        self._pub = self.create_publisher(Image, topics.CAMERA_IMAGE, qos.IMAGE_PUBLISH)
        self._diag = Diagnostics(self, "camera")
        self._sent, self._late, self._state = 0, 0, "publishing"
        self._n_last, self._t_last = 0, time.monotonic()
        self.create_timer(self.p["diagnostics_period_s"], self._diagnose)
        self._finished_at: float | None = None
        self.create_timer(0.1, self._exit_when_finished)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def on_shutdown(self) -> None:
        """End the publishing thread before the context goes (a daemon thread killed inside
        a publish aborts the process)."""
        self._stop.set()
        self._thread.join(5.0)

    def _preload(self, limit_mb: float) -> list[Image]:
        """Every frame of the source as a ready message (only the stamp changes later)."""
        msgs, size = [], 0
        self.get_logger().info(f"{self.p['source']}: decoding into memory")
        for fr in prefetch(self._src):
            size += fr.image.nbytes
            if size > limit_mb * 1e6:
                raise TrackingError(
                    f"{self.p['source']} holds more than preload_mb={limit_mb:g} "
                    f"MB of frames ({len(msgs) + 1} decoded of {len(self._src)}); raise "
                    "preload_mb or set it to 0 (decode while publishing)"
                )
            msgs.append(array_to_image(fr.image, Time(), self.p["frame_id"]))
        return msgs

    def _messages(self) -> Iterator[Image]:
        while True:
            if self._frames is not None:
                yield from self._frames
            else:
                for fr in prefetch(self._src):  # decode ahead on the other core
                    yield array_to_image(fr.image, Time(), self.p["frame_id"])
            if not self.p["loop"]:
                return

    def _run(self) -> None:
        period = 1.0 / self.p["fps"]
        k, t0_wall, t0_ns = 0, time.monotonic(), self.get_clock().now().nanoseconds
        try:
            with closing(self._messages()) as msgs:
                for msg in msgs:
                    delay = t0_wall + k * period - time.monotonic()
                    if delay > 0 and self._stop.wait(delay):
                        return
                    elif delay < -period:
                        self._late += 1  # decoding is slower than the true rate
                    if self._stop.is_set():
                        return
                    stamp = msg.header.stamp
                    stamp.sec, stamp.nanosec = divmod(t0_ns + int(k * period * 1e9), 10**9)
                    try:
                        self._pub.publish(msg)
                    except Exception:
                        if not self._stop.is_set():
                            raise
                        return  # shutting down: the publisher is going
                    self._sent += 1
                    k += 1
        except TrackingError as e:
            self.get_logger().error(str(e))
            self._state = f"error: {e}"
            return
        self._state = "source finished"
        self.get_logger().info(f"{self.p['source']}: finished after {self._sent} frames; exiting")
        self._finished_at = time.monotonic()

    def _exit_when_finished(self) -> None:
        # 0.5 s after the last frame, so that reliable subscribers still receive it
        if self._finished_at is not None and time.monotonic() - self._finished_at > 0.5:
            raise SystemExit(0)

    def _diagnose(self) -> None:
        now = time.monotonic()
        rate = (self._sent - self._n_last) / max(now - self._t_last, 1e-9)
        self._n_last, self._t_last = self._sent, now
        level = "error" if self._state.startswith("error") else ("warn" if self._late else "ok")
        self._diag.publish(
            level,
            self._state,
            {
                "frames_sent": self._sent,
                "rate_hz": f"{rate:.1f}",
                "target_fps": self.p["fps"],
                "frames_late": self._late,
            },
        )


def main(args=None) -> None:
    use_large_frame_profile()  # before rclpy.init: the participant takes it at creation
    raise SystemExit(run_node(CameraNode, args, name="camera_node", errors=(TrackingError,)))


if __name__ == "__main__":
    main()
