"""The rig's per-message paths that issue 15 changed, old way against new way in one process
(serialization only, but for the executor's: one subscription fed by a child process):
bench/e2e.py prints these ratios before the rig run.

* camera publish: an Image message built and serialized per frame (what rclpy's publish of a
  message does before the middleware) vs rig/image_out.py's CDR bytes from a template;
* camera intake: every 500 Hz world state deserialized vs the stamp read from the bytes and only
  the states that become 100 fps frames deserialized;
* camera state: a world state that becomes a frame deserialized into a HybridState (what the
  camera did) vs the fields drawn read from its bytes (rig/state_cdr.py);
* camera render: the scene computed twice (the outside-the-frame check, then the frame) and
  repainted from scratch per frame vs computed once and only the last frame's strokes and
  marker patches cleared, into one output buffer (FrameRenderer reuse; same frames); CPU of
  this thread, alternated;
* camera markers: the six markers' coverage and paint per frame, numpy vs compiled loops
  (the same pixels); CPU time of this thread;
* camera threads: the camera's CPU per frame at 100 frames/s (render, then sleep until the
  next frame) with OpenCV's default thread pool (its workers busy-wait after each parallel
  call) vs one thread (cv2.setNumThreads(1), the camera node's setting); process CPU;
* sim publish: one 500 Hz sim's serialization per 20 ms tick (10 states): a JointState per
  state, four SampleBlocks per tick and the state templates filled field by field vs joint
  states at 50 Hz, the SampleBlocks of three ticks at once (electrical_block_s 0.05) and the
  templates filled by three index assignments; the publishes saved (rclpy + middleware ~40 us each,
  the recorder's ~250 us each) come on top of this ratio;
* sim teng: PredictedTeng per 20 ms tick, the numpy path vs the uniform grid's compiled loop
  (the same results, tests/unit/leaf_sim/test_electrical.py); CPU time of this thread;
* sim blocks: a SampleBlock built and serialized with its values as a numpy array vs as the
  array.array the message stores; CPU time of this thread;
* world states: the world's /rig/world/state, CPU of this process per second of model time
  (one raw subscriber process), every 500 Hz state vs state_rate_hz 100 (the camera's fps);
* compare tick, 30 s into a run (500 Hz model, 100 fps measurement, 20 Hz ticks): the old
  estimators and the contact transitions recomputed over the whole run per tick vs the new
  estimators and the transitions extended by the new rows (bench/compare_parts.py);
* executor: the CPU per message of one subscription (HybridState at 2000 msg/s from a child
  process, deserialized as compare_node and the camera take it, and raw as the recorder takes
  it) served by rclpy's SingleThreadedExecutor vs the EventsExecutor (leaf_common.node's
  default), both in this process, alternated; the CPU is this process's (rclpy, the executor
  and the middleware's receive threads), so the ratio is the whole per-message saving.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time

import numpy as np


def _best(fn, repeat: int = 5, number: int = 20) -> float:
    """Seconds per call, the best of `repeat` rounds (the least disturbed on a busy machine)."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


def camera_publish() -> tuple[float, float]:
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import Image

    from leaf_lab.rig.image_out import ImageSerializer

    frame = np.random.default_rng(0).integers(0, 256, (560, 560), dtype=np.uint8)
    ser = ImageSerializer(560, 560, "virtual_camera")

    def old():
        img = Image(height=560, width=560, encoding="mono8", is_bigendian=0, step=560)
        img.header.frame_id = "virtual_camera"
        img.data = frame.tobytes()
        serialize_message(img)

    return _best(old), _best(lambda: ser.serialize(1, 2, frame))


def camera_intake() -> tuple[float, float]:
    """Per 5 world states (one frame at 100 fps from 500 Hz)."""
    import struct

    from rclpy.serialization import deserialize_message, serialize_message

    from leaf_interfaces.msg import HybridState

    raws = []
    for k in range(5):
        m = HybridState()
        m.header.stamp.sec, m.header.stamp.nanosec = 100, k * 2_000_000
        raws.append(serialize_message(m))
    stamp = struct.Struct("<iI")

    def old():
        for r in raws:
            deserialize_message(r, HybridState)

    def new():
        for k, r in enumerate(raws):
            sec, ns = stamp.unpack_from(r, 4)
            if k == 0:
                deserialize_message(r, HybridState)

    return _best(old, number=200), _best(new, number=200)


def _world_states(n: int = 40) -> list:
    from leaf_lab.rig.camera_render import DEFAULT_GEOMETRY

    out = []
    for k in range(n):
        t = 0.01 * k
        out.append(
            {
                "natural": (-0.3 + 0.2 * np.sin(3 * t), -0.2 + 0.3 * np.sin(5 * t)),
                "artificial": (0.2 + 0.2 * np.sin(3 * t), 0.1 + 0.3 * np.sin(4 * t)),
            }
        )
    return out, DEFAULT_GEOMETRY


def camera_state() -> tuple[float, float]:
    """Per world state that becomes a frame (a rigid world's HybridState, frame_id 'world')."""
    from rclpy.serialization import deserialize_message, serialize_message

    from leaf_interfaces.msg import HybridState
    from leaf_lab.rig.camera_render import LEAVES, LeafPose
    from leaf_lab.rig.state_cdr import read_camera_state

    m = HybridState(t_model_s=1.5)
    m.header.stamp.sec, m.header.frame_id = 100, "world"
    m.natural.phi_rad, m.artificial.theta_e_rad = -0.3, 0.2
    raw = serialize_message(m)

    def old():
        msg = deserialize_message(raw, HybridState)
        return {leaf: LeafPose.of(getattr(msg, leaf), leaf) for leaf in LEAVES}

    def new():
        st = read_camera_state(raw)
        return {leaf: LeafPose.of(getattr(st, leaf), leaf) for leaf in LEAVES}

    return _best(old, number=200), _best(new, number=200)


def camera_render(rounds: int = 40, frames: int = 20) -> tuple[float, float]:
    """Per frame, 560 x 560 from the leaves' reach, the leaves moving (40 poses in turn), on
    one OpenCV thread as in the node; CPU time of this thread, old and new alternated (the
    difference is a few tens of us: wall-clock bests do not resolve it on a busy machine)."""
    import cv2

    from leaf_lab.rig.camera_render import CameraRenderer, RenderSettings, reach_view

    poses, geometry = _world_states()
    calib, settings = reach_view(geometry, 560, 560), RenderSettings(width=560, height=560)
    old_r = CameraRenderer(calib, settings, geometry)
    new_r = CameraRenderer(calib, settings, geometry, reuse=True)

    def old(a):
        old_r.markers_px(a)
        old_r.render(a)

    def new(a):
        new_r.render(a, new_r.scene_px(a))

    default = cv2.getNumThreads()
    cv2.setNumThreads(1)
    spent = {old: 0.0, new: 0.0}
    try:
        for r in range(rounds):
            for fn in (old, new):
                t0 = time.thread_time()
                for k in range(frames):
                    fn(poses[(r * frames + k) % len(poses)])
                spent[fn] += time.thread_time() - t0
    finally:
        cv2.setNumThreads(default)
    return spent[old] / (rounds * frames), spent[new] / (rounds * frames)


def camera_markers(frames: int = 200) -> tuple[float, float]:
    """Per frame, the six markers of the 560 x 560 view (coverage + paint): the numpy formula
    and per-patch numpy paint vs the compiled loops (the same pixels,
    tests/unit/leaf_tracking/test_synthetic.py); CPU time of this thread, alternated."""
    from leaf_lab.rig.camera_render import CameraRenderer, RenderSettings, reach_view
    from leaf_tracking.synthetic import _disk_coverage_numpy, compile_kernels, disk_coverage

    poses, geometry = _world_states()
    r = CameraRenderer(
        reach_view(geometry, 560, 560), RenderSettings(width=560, height=560), geometry, True
    )
    fr = r._frame
    xys = [np.array(list(r.markers_px(p).values()), np.float64) for p in poses]
    img = np.full((560, 560), 40.0, np.float32)
    compile_kernels()

    def old():
        for k in range(frames):
            fr._paint_numpy(img, *_disk_coverage_numpy(xys[k % len(xys)], fr.radius_px))

    def new():
        for k in range(frames):
            fr._paint(img, *disk_coverage(xys[k % len(xys)], fr.radius_px))

    return tuple(_alternated([(old, frames), (new, frames)], rounds=4))


def camera_threads(frames: int = 150) -> tuple[float, float]:
    """Process CPU per frame rendered at 100 frames/s: OpenCV's default threads vs one."""
    import cv2

    from leaf_lab.rig.camera_render import CameraRenderer, RenderSettings, reach_view

    poses, geometry = _world_states()
    r = CameraRenderer(
        reach_view(geometry, 560, 560), RenderSettings(width=560, height=560), geometry, True
    )
    default = cv2.getNumThreads()

    def per_frame(threads: int) -> float:
        cv2.setNumThreads(threads)
        c0 = time.process_time()
        for k in range(frames):
            r.render(poses[k % len(poses)])
            time.sleep(0.01)
        return (time.process_time() - c0) / frames

    try:
        runs = [(per_frame(default), per_frame(1)) for _ in range(2)]
    finally:
        cv2.setNumThreads(default)
    return min(a for a, _ in runs), min(b for _, b in runs)


def _old_fill(self, stamps_ns, floats, bools):
    """leaf_sim.ros_convert._Template.fill before issue 15's change: one assignment a field."""
    n, size = stamps_ns.size, self.base.size
    buf = np.tile(self.base, (n, 1))
    sec, nsec = np.divmod(stamps_ns, 1_000_000_000)
    buf[:, self.sec_off : self.sec_off + 4] = sec.astype("<i4").view(np.uint8).reshape(n, 4)
    buf[:, self.nsec_off : self.nsec_off + 4] = nsec.astype("<u4").view(np.uint8).reshape(n, 4)
    f8 = np.ascontiguousarray(floats, dtype="<f8").view(np.uint8).reshape(n, -1, 8)
    for j, off in enumerate(self.float_off):
        buf[:, off : off + 8] = f8[:, j, :]
    for j, off in enumerate(self.bool_off):
        buf[:, off] = bools[:, j]
    raw = buf.tobytes()
    return [raw[i * size : (i + 1) * size] for i in range(n)]


def sim_publish() -> tuple[float, float]:
    """Per 20 ms tick of a 500 Hz sim (10 states): serialization of what it publishes."""
    from rclpy.serialization import serialize_message

    from leaf_sim.electrical import Block, PredictedTeng
    from leaf_sim.live import LiveSim
    from leaf_sim.params import load_pair
    from leaf_sim.ros_convert import StateSerializer, sample_blocks
    from leaf_sim.sample_buffer import SampleBuffer

    pair = load_pair(overrides={"mu": 0.6})
    sim = LiveSim(pair, 500.0)
    ticks = [sim.due_columns(0.02 * (k + 1))[0] for k in range(30)]
    teng = PredictedTeng(__import__("leaf_common.teng", fromlist=["TengParams"]).TengParams())
    blocks = [teng.feed(c["t_s"], np.maximum(c["gap_m"], 0.0)) for c in ticks]
    ser = StateSerializer(serialize_message)
    period = 1 / 500

    def electrical(block, first):
        for msg in sample_blocks(block, 0, "world", first, period):
            serialize_message(msg)
        serialize_message(sample_blocks(block, 0, "world", first, period)[0])  # the gap's

    def old():
        for c, b in zip(ticks, blocks):
            ser.serialize(c, 0, "world", pair)
            electrical(b, 0)

    buf = SampleBuffer(0.05)
    every = 10  # 500 Hz / 50 Hz

    def new():
        for k, (c, b) in enumerate(zip(ticks, blocks)):
            ser.serialize(c, 0, "world", pair, np.arange((-k * 10) % every, 10, every))
            buf.add(b.t_s, {"q": b.charge_c, "i": b.current_a, "v": b.voltage_v, "g": b.t_s})
            got = buf.take(period)
            if got is not None:
                t, col = got
                electrical(Block(t, col["q"], col["i"], col["v"]), 0)

    ser_new = ser
    ser = StateSerializer(serialize_message)  # old: the templates filled field by field
    ser.serialize(ticks[0], 0, "world", pair)
    for tpl in (*ser._hs.values(), *ser._js.values()):
        tpl.fill = _old_fill.__get__(tpl)
    n = len(ticks)
    old_s = _best(old, number=3)
    ser = ser_new
    new_s = _best(new, number=3)
    return old_s / n, new_s / n


def _sim_ticks(n: int = 150):
    """n 20 ms ticks of a 500 Hz sim (mu 0.6, U 5 m/s: repeated impacts) and their TENG gaps."""
    from leaf_sim.live import LiveSim
    from leaf_sim.params import load_pair

    pair = load_pair(overrides={"mu": 0.6, "wind.speed_mps": 5.0})
    sim = LiveSim(pair, 500.0)
    ticks = [sim.due_columns(0.02 * (k + 1))[0] for k in range(n)]
    gaps = [np.where(c["laminae_in_contact"], 0.0, c["gap_m"]) for c in ticks]
    return pair, ticks, gaps


def _alternated(fns, rounds: int = 6) -> list[float]:
    """CPU seconds of this thread per call of each fn(), alternated, the best round each."""
    best = [float("inf")] * len(fns)
    for _ in range(rounds):
        for k, (fn, calls) in enumerate(fns):
            t0 = time.thread_time()
            fn()
            best[k] = min(best[k], (time.thread_time() - t0) / calls)
    return best


def sim_teng() -> tuple[float, float]:
    """Per 20 ms tick (10 states at 500 Hz): PredictedTeng.feed + ready, the numpy path
    (FAST off: ~40 numpy calls a tick) vs the uniform grid's compiled loop (same results)."""
    import leaf_sim.electrical as electrical
    from leaf_common.teng import TengParams

    _, ticks, gaps = _sim_ticks()

    def run(fast: bool):
        electrical.FAST = fast
        teng = electrical.PredictedTeng(TengParams())
        for c, g in zip(ticks, gaps):
            teng.feed(c["t_s"], g)
            teng.ready(c["t_s"][0])

    try:
        run(True)  # compiled (numba's cache) before timing
        old, new = _alternated([(lambda: run(False), len(ticks)), (lambda: run(True), len(ticks))])
    finally:
        electrical.FAST = True
    return old, new


def sim_blocks() -> tuple[float, float]:
    """Per SampleBlock of 30 samples (a sim's 60 ms block) built and serialized: values as a
    numpy array (checked and converted element by element) vs the array.array it stores."""
    from rclpy.serialization import serialize_message

    from leaf_interfaces.msg import SampleBlock
    from leaf_sim.ros_convert import float64_values

    v = np.random.default_rng(1).normal(size=30)

    def old():
        for _ in range(50):
            serialize_message(SampleBlock(quantity="charge", unit="C", values=v))

    def new():
        for _ in range(50):
            serialize_message(SampleBlock(quantity="charge", unit="C", values=float64_values(v)))

    return tuple(_alternated([(old, 50), (new, 50)]))


_SUBSCRIBER = """
import sys, rclpy
from leaf_interfaces.msg import HybridState
rclpy.init()
node = rclpy.create_node("world_bench_sub")
node.create_subscription(HybridState, "world_bench", lambda m: None, 1000, raw=True)
try:
    rclpy.spin(node)
except Exception:  # terminated: rclpy's SIGTERM handler shut the context down
    if rclpy.ok():
        raise
"""


def world_states(rounds: int = 2, ticks: int = 50) -> tuple[float, float]:
    """The rig's world, CPU of this process (rclpy, serialization, the middleware's threads)
    per second of model time at 50 ticks/s, one raw subscriber process (the camera's; the
    rig's recorder is a second one): every 500 Hz state serialized and published vs
    state_rate_hz 100 (leaf_sim.state_rate: the camera's 100 frames/s); also printed: the
    same with no states sent."""
    import rclpy
    from rclpy.serialization import serialize_message

    from leaf_interfaces.msg import HybridState
    from leaf_sim.ros_convert import StateSerializer
    from leaf_sim.state_rate import StatePicker

    pair, cols, _ = _sim_ticks(ticks)
    domain = 151 + (os.getpid() + 7) % 50
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    sub = subprocess.Popen([sys.executable, "-c", _SUBSCRIBER], env=env)
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    spent: dict[float, list[float]] = {500.0: [], 100.0: [], 1e-3: []}
    try:
        node = rclpy.create_node("world_bench_pub", context=ctx)
        pub = node.create_publisher(HybridState, "world_bench", 1000)
        t_end = time.monotonic() + 20.0
        while pub.get_subscription_count() == 0 and time.monotonic() < t_end:
            time.sleep(0.05)
        if pub.get_subscription_count() == 0:
            raise RuntimeError("world_states bench: the subscriber process was not discovered")
        time.sleep(0.5)  # matching settles
        ser = StateSerializer(serialize_message)
        empty = np.zeros(0, dtype=np.int64)
        for rate in [500.0, 100.0, 1e-3] * rounds:
            picker = StatePicker(rate, 500.0)
            c0, t = time.process_time(), time.monotonic()
            for c in cols:
                _, raw = ser.serialize(c, 0, "world", pair, empty, picker.rows(c["t_s"]))
                for r in raw:
                    pub.publish(r)
                t += 0.02
                time.sleep(max(0.0, t - time.monotonic()))
            spent[rate].append((time.process_time() - c0) / (ticks * 0.02))
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
        sub.terminate()
        sub.wait(10)
    # the part that does not scale with the states sent: the ticks' serialization of no rows,
    # the pacing, the middleware's own threads (only the t = 0 state published)
    print(f"world_states: {min(spent[1e-3]) * 1e3:.1f} ms CPU per second with no states sent")
    return min(spent[500.0]), min(spent[100.0])


def compare_tick(run_s: float = 30.0) -> tuple[float, float]:
    """compare_node's tick, old estimators and whole-run transitions vs new (CPU time):
    bench/compare_parts.py, where the comparison's own bench keeps it."""
    from compare_parts import compare_tick as tick

    return tick(run_s)


_PUBLISHER = """
import sys, time, rclpy
from rclpy.serialization import serialize_message
from leaf_interfaces.msg import HybridState
rate, burst = float(sys.argv[1]), 20
rclpy.init()
node = rclpy.create_node("executor_bench_pub")
pub = node.create_publisher(HybridState, "executor_bench", 1000)
raw = serialize_message(HybridState())
period, t = burst / rate, time.monotonic()
try:
    while rclpy.ok():
        for _ in range(burst):
            pub.publish(raw)
        t += period
        time.sleep(max(0.0, t - time.monotonic()))
except Exception:  # terminated: rclpy's SIGTERM handler shut the context down
    if rclpy.ok():
        raise
"""


def executor(raw: bool, rate: float = 2000.0, seconds: float = 2.0, rounds: int = 2):
    """(single_threaded, events) CPU seconds per message received; see the module doc."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.experimental.events_executor import EventsExecutor

    from leaf_interfaces.msg import HybridState

    domain = 151 + os.getpid() % 50  # outside the tests' 1..100 and bench/e2e.py's 101..150
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    pub = subprocess.Popen([sys.executable, "-c", _PUBLISHER, str(rate)], env=env)
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    per = {"single_threaded": [], "events": []}
    try:
        node = rclpy.create_node("executor_bench_sub", context=ctx)
        got = [0]
        node.create_subscription(
            HybridState,
            "executor_bench",
            lambda m: got.__setitem__(0, got[0] + 1),
            1000,
            raw=raw,
        )
        for kind in ["single_threaded", "events"] * (rounds + 1):
            ex = (SingleThreadedExecutor if kind == "single_threaded" else EventsExecutor)(
                context=ctx
            )
            ex.add_node(node)
            t_end = time.monotonic() + 0.3  # the matching / the new executor settles
            while time.monotonic() < t_end:
                ex.spin_once(timeout_sec=0.05)
            n0, c0, t_end = got[0], time.process_time(), time.monotonic() + seconds
            while time.monotonic() < t_end:
                ex.spin_once(timeout_sec=0.05)
            n, cpu = got[0] - n0, time.process_time() - c0
            ex.remove_node(node)
            ex.shutdown(timeout_sec=1.0)
            if n > rate * seconds / 4:  # the first round only warms up discovery
                per[kind].append(cpu / n)
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
        pub.terminate()
        pub.wait(10)
    if not per["single_threaded"] or not per["events"]:
        raise RuntimeError("executor bench: the subscription received (almost) nothing")
    return min(per["single_threaded"]), min(per["events"])


def run() -> dict[str, float]:
    out = {}
    for key, fn, unit in (
        ("camera_publish", camera_publish, "per frame"),
        ("camera_intake", camera_intake, "per frame (5 states)"),
        ("camera_state", camera_state, "per world state that becomes a frame"),
        ("camera_render", camera_render, "per 560x560 frame, leaves moving"),
        ("camera_markers", camera_markers, "CPU per frame of the six markers"),
        ("camera_threads", camera_threads, "CPU per frame at 100 frames/s"),
        ("sim_publish", sim_publish, "serialization per 20 ms tick of a 500 Hz sim"),
        ("sim_teng", sim_teng, "CPU per 20 ms tick of the TENG prediction"),
        ("sim_blocks", sim_blocks, "CPU per 30-sample SampleBlock built and serialized"),
        ("world_states", world_states, "CPU per second of the world's /rig/world/state"),
        ("compare_tick", compare_tick, "per tick, 30 s into a run"),
        ("executor_msg", lambda: executor(False), "per HybridState taken (deserialized)"),
        ("executor_raw", lambda: executor(True), "per HybridState taken raw"),
    ):
        old, new = fn()
        out[key] = old / new
        print(
            f"{key}: old {old * 1e6:.0f} us, new {new * 1e6:.0f} us {unit}: ratio {old / new:.1f}x"
        )
    return out


if __name__ == "__main__":
    run()
