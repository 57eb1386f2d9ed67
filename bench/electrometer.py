"""Benchmark of leaf_electrometer: driver read rate, waveform parsing, event detection.

Each figure comes with a baseline measured in the same process:
  read_ratio     readings/s through Keithley6517B.read() (query + full parse) over a bare
                 pyvisa ``query(':READ?')`` loop, both against the same virtual 6517B on loopback
                 (NPLC 0.01); target >= 0.9
  wave_parse_ms  1 M-point WORD block (IEEE header check + codes -> volts), median of 7;
                 baseline pyvisa.util.from_ieee_block + the same arithmetic; target <= 50 ms
  detect_msps    EventDetector on 10 M samples of spiky noise, one core; baseline
                 scipy.signal.find_peaks on the same samples; target >= 10 M samples/s
  ring_parse_kps the strict buffer parser (readings.parse_buffer: every configured element
                 checked) on a 1000-reading :TRAC:DATA? reply, k readings/s, median of 7;
                 baseline the lenient element-by-element parser it replaced (parse_readings);
                 continuous mode parses the ring ~4 times per reading, at 500 readings/s
                 that needs >= 2 k readings/s
  chain_cpu_ratio  CPU of the whole electrometer chain in this process (virtual 6517B on
                 loopback, its signal thread, the driver with its :FETC? probes, ring reads and
                 detector) per second, the old settings (1 s blocks, probes every 5 ms, every
                 reading of each ring read parsed) over the new defaults (50 ms blocks out of a
                 4 s ring, probes every 12.5 ms, only the readings still needed parsed), the
                 two alternating; chain_delay_ms the new defaults' block delay (host time a
                 block is handed out - its last reading's stamp), mean (its old: printed)
  intake_ratio   the virtual 6517B's intake of the world's gap blocks (20 samples each):
                 per sample (LiveGap.push, as before) over per block (push_many)
  ring_read_ratio  the driver's parse of one poll of the default ring (4 s at 2 ms: 2000
                 readings, 25 of them new), CPU: every reading's number read (before issue
                 15's second round) over only the newest run's (``parse_buffer(floor=)``),
                 median of 200 polls each, the reply oldest first and in memory order
  virtual_fill_ratio  the virtual 6517B answering 50 ms :TRAC:DATA? polls of a 4 s ring at
                 2 ms (fake clock, 20 s of readings), CPU: one integration (lock, advance,
                 numpy mean) per reading as before over the batched fill
  clock_fit_ratio  the ClockMap's refit after a new bound (each block's stamp; 20 a second),
                 with the bounds of a 600 s window (probes every 12.5 ms, 0.1 s buckets:
                 6000 lower and 6000 upper bounds): arrays from lists and a hull over every
                 bound (as before) over the cached chunk hulls and array views, median
  ring_transfer_ratio  one ring read of the defaults (~94 kB over loopback from the virtual
                 6517B) through the transport, CPU: pyvisa-py's 4 kB socket reads in 20 kB
                 chunks (before) over the transport's RECV_CHUNK, alternating, median of 60
  chain_code_ratio  CPU of the chain in this process (as chain_cpu_ratio) with the default
                 settings, the previous code (every ring number read, readings integrated
                 one by one) over the current, alternating
Run: python bench/electrometer.py   (about 90 s)
"""

from __future__ import annotations

import statistics
import time

import machine  # bench/machine.py: states the CPU and the load before the run
import numpy as np
import pyvisa
from pyvisa.util import from_ieee_block
from scipy.signal import find_peaks

from leaf_electrometer.detection import EventDetector
from leaf_electrometer.gap_sources import flapping_gap
from leaf_electrometer.infiniivision import Preamble, convert
from leaf_electrometer.keithley6517b import Keithley6517B
from leaf_electrometer.readings import Layout, parse_buffer, parse_readings
from leaf_electrometer.scpi_server import ScpiServer
from leaf_electrometer.transport import parse_block
from leaf_electrometer.virtual_6517b import Virtual6517B
from leaf_electrometer.virtual_signal import SignalThread, VirtualSignal


def bench_read() -> tuple[float, float]:
    signal = VirtualSignal(flapping_gap())
    thread = SignalThread(signal).start()
    with ScpiServer(Virtual6517B(signal).handle, port=0) as srv:
        res = f"TCPIP::127.0.0.1::{srv.port}::SOCKET"
        k = Keithley6517B(res)
        k.configure("charge", range_value=2e-9, nplc=0.01)
        rm = pyvisa.ResourceManager("@py")
        bare = rm.open_resource(res, read_termination="\n", write_termination="\n")
        import socket  # same socket options as the driver, so only the driver's work differs

        sock = rm.visalib.sessions[bare.session].interface
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        # alternate call by call so that the load of a shared machine hits both alike
        t_drv = t_raw = 0.0
        n = 0
        t_end = time.perf_counter() + 8.0
        while time.perf_counter() < t_end:
            t0 = time.perf_counter()
            k.read()
            t1 = time.perf_counter()
            bare.query(":READ?")
            t2 = time.perf_counter()
            t_drv += t1 - t0
            t_raw += t2 - t1
            n += 1
        bare.close()
        k.close()
    thread.stop()
    return n / t_drv, n / t_raw


def bench_wave() -> tuple[float, float]:
    rng = np.random.default_rng(0)
    codes = rng.integers(1, 65536, 1_000_000).astype(">u2")
    payload = codes.tobytes()
    data = b"#8" + f"{len(payload):08d}".encode() + payload
    pre = Preamble.parse("1,0,1000000,1,1e-8,0,0,6.1e-4,0,32768")
    ours, base = [], []
    for _ in range(7):
        t0 = time.perf_counter()
        v = convert(parse_block(data), pre)
        ours.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        arr = np.asarray(from_ieee_block(data, datatype="H", is_big_endian=True))
        w = (arr.astype(np.float64) - pre.y_reference) * pre.y_increment + pre.y_origin
        base.append(time.perf_counter() - t0)
    assert v.size == w.size == 1_000_000
    return statistics.median(ours) * 1e3, statistics.median(base) * 1e3


def bench_detect() -> tuple[float, float, int]:
    rng = np.random.default_rng(1)
    fs, n = 100_000.0, 10_000_000
    x = rng.normal(0, 50e-9, n)
    idx = np.arange(5000, n - 5000, int(fs / 12))  # 12 events/s
    x[idx] += np.where(np.arange(idx.size) % 2, 1.5e-6, -1.5e-6)
    det = EventDetector("current", 1 / fs)
    det.warm_up()
    t0 = time.perf_counter()
    events = []
    for k in range(0, n, 1_000_000):
        events += det.process(x[k : k + 1_000_000], k / fs)
    ours = n / (time.perf_counter() - t0) / 1e6
    t0 = time.perf_counter()
    find_peaks(np.abs(x), height=8 * 50e-9, distance=int(0.01 * fs))
    base = n / (time.perf_counter() - t0) / 1e6
    return ours, base, len(events) - idx.size


def bench_ring_parse() -> tuple[float, float]:
    text = ",".join(
        f"{-1e-10 * (k % 7):+.6E}NCOUL,+{0.002 * k:015.3f}secs,+{k:05d}RDNG#" for k in range(1000)
    )
    layout = Layout.of(("READ", "STAT", "UNIT", "TST", "RNUM"))

    def rate(fn) -> float:
        times = []
        for _ in range(7):
            t0 = time.perf_counter()
            readings, bad = fn()
            times.append(time.perf_counter() - t0)
            assert len(readings) == 1000 and bad == 0
        return 1000 / statistics.median(times) / 1e3

    return rate(lambda: parse_buffer(text, layout)), rate(
        lambda: parse_readings(text, strict=False)
    )


def _old_ring_parse(text: str, layout: Layout, want):
    """The ring read's parse before: every reading's number read, the wanted pieces field by
    field (the baseline of ring_read_ratio)."""
    from leaf_electrometer.readings import _parse_fields

    body = text.strip()
    pieces = body.split("RDNG#")
    n = len(pieces) - 1
    if body.count("RDNG#,") != n - (not pieces[-1]):
        raise AssertionError("the bench's reply is clean")
    numbers = np.fromiter((int(p.rpartition(",")[2]) for p in pieces[:-1]), np.int64, n)
    readings = []
    for k in np.flatnonzero(np.asarray(want(numbers), dtype=bool)):
        piece = pieces[k][1:] if k else pieces[k]
        readings += _parse_fields((piece + "RDNG#").split(","), layout)[0]
    return readings


def bench_ring_read(polls: int = 200) -> dict[str, tuple[float, float]]:
    """{order: (old, new) CPU seconds per poll} for one poll of the default ring."""
    fields = [
        f"{-1e-10 * (k % 7):+.6E}NVDC,+{12.345 + 0.002 * k:011.3f}secs,+{k:05d}RDNG#"
        for k in range(1000, 3000)
    ]
    layout = Layout.of(("READ", "STAT", "UNIT", "TST", "RNUM"))
    floor = 2975  # the 25 readings of the newest 50 ms

    def want(n):
        return n >= floor

    replies = {
        "oldest_first": ",".join(fields),
        "memory_order": ",".join(fields[1200:] + fields[:1200]),  # positions = number % 2000
    }
    out = {}
    for order, text in replies.items():
        base = _old_ring_parse(text, layout, want)
        got, bad = parse_buffer(text, layout, want, floor)
        assert bad == 0 and sorted(r.number for r in got) == sorted(r.number for r in base)
        assert len(got) == 25
        old, new = [], []
        for _ in range(polls):  # alternating, so that a shared machine's load hits both
            t0 = time.thread_time()
            _old_ring_parse(text, layout, want)
            t1 = time.thread_time()
            parse_buffer(text, layout, want, floor)
            t2 = time.thread_time()
            old.append(t1 - t0)
            new.append(t2 - t1)
        out[order] = (statistics.median(old), statistics.median(new))
    return out


def _per_reading_take_due(self, k, end, t_first, period, now):
    """The virtual 6517B's buffer fill before: one integration per reading."""
    n = 0
    while k + n < end:
        t_k = t_first + (k + n) * period
        if t_k > now:
            break
        self.buffer.append(self._format(self._integrate(t_k), t_k, k + n))
        n += 1
    return n


def bench_virtual_fill(seconds: float = 20.0) -> tuple[float, float]:
    """(old, new) CPU seconds per second of readings: 50 ms polls of a 4 s ring at 2 ms."""
    times = {True: 0.0, False: 0.0}
    for _ in range(2):
        for batched in (False, True):
            now = {"t": 0.0}
            signal = VirtualSignal(flapping_gap(), clock=lambda now=now: now["t"], history_s=5.0)
            inst = Virtual6517B(signal)
            if not batched:
                inst._take_due = _per_reading_take_due.__get__(inst)
            inst.handle(":SYST:ZCH OFF;:SENS:FUNC 'VOLT';:SENS:VOLT:NPLC 0.01")
            inst.handle(":TRAC:CLE;:TRAC:POIN 2000;:TRAC:FEED:CONT ALW;:TRIG:SOUR TIM")
            inst.handle(":TRIG:TIM 0.002;:TRIG:COUN INF;:INIT")
            t0 = time.thread_time()
            for _ in range(int(seconds / 0.05)):
                now["t"] += 0.05
                inst.handle(":TRAC:DATA?")
            times[batched] += time.thread_time() - t0
    return times[False] / (2 * seconds), times[True] / (2 * seconds)


def _chain(
    points: int,
    ring_s: float,
    probe_s: float,
    parse_all: bool,
    run_s: float,
    old_code: bool = False,
):
    """(CPU seconds per second, mean block delay [s]) of a virtual 6517B + driver in process."""
    from leaf_electrometer import acquisition as acq_mod

    signal = VirtualSignal(flapping_gap())
    thread = SignalThread(signal).start()
    inst = Virtual6517B(signal)
    with ScpiServer(inst.handle, port=0) as srv:
        cfg = acq_mod.AcquisitionConfig(
            resource=f"TCPIP::127.0.0.1::{srv.port}::SOCKET",
            function="voltage",
            nplc=0.12,
            points=points,
            ring_s=ring_s,
            probe_s=probe_s,
        )
        acq = acq_mod.Acquisition(cfg)
        if parse_all:  # the parse before: every reading of every ring read
            want = acq_mod._Ring.want
            acq_mod._Ring.want = lambda self, n: np.ones(n.size, dtype=bool)
        if old_code:  # the code before: every ring number read, readings one by one
            floor = acq_mod._Ring.floor
            acq_mod._Ring.floor = lambda self: None
            inst._take_due = _per_reading_take_due.__get__(inst)
        acq.start()
        delays = []
        try:
            t_go = None
            deadline = time.monotonic() + run_s + 15.0
            while time.monotonic() < deadline:
                try:
                    block, _ = acq.blocks.get(timeout=0.2)
                except Exception:  # noqa: BLE001 - queue.Empty
                    continue
                now = time.time()
                if t_go is None:  # the first blocks come at once after the 2 s hold
                    t_go, cpu0 = time.monotonic() + 1.0, None
                    continue
                if cpu0 is None and time.monotonic() >= t_go:
                    cpu0, w0 = time.process_time(), time.monotonic()
                if cpu0 is not None:
                    delays.append(now - (block.t0_s + block.values.size * block.period_s))
                    if time.monotonic() - w0 >= run_s:
                        break
            cpu = (time.process_time() - cpu0) / (time.monotonic() - w0)
        finally:
            acq.stop()
            if parse_all:
                acq_mod._Ring.want = want
            if old_code:
                acq_mod._Ring.floor = floor
    thread.stop()
    return cpu, float(np.mean(delays))


def bench_chain(rounds: int = 2, run_s: float = 6.0) -> tuple[float, float, float, float]:
    """(old CPU, new CPU [cores], old delay, new delay [s]): medians over alternating runs."""
    old_cpu, new_cpu, old_d, new_d = [], [], [], []
    for _ in range(rounds):
        c, d = _chain(500, 2.0, 0.005, True, run_s)
        old_cpu.append(c)
        old_d.append(d)
        c, d = _chain(25, 4.0, 0.0125, False, run_s)
        new_cpu.append(c)
        new_d.append(d)
    med = statistics.median
    return med(old_cpu), med(new_cpu), med(old_d), med(new_d)


def bench_clock_fit(window_s: float = 600.0, fits: int = 40) -> tuple[float, float]:
    """(old, new) CPU seconds per refit of a ClockMap holding ``window_s`` of bounds."""
    from leaf_electrometer.clock_map import ClockMap, _envelope_slope

    rng = np.random.default_rng(3)
    cm = ClockMap()
    for k in range(24):
        cm.add(0.001 * k, 100.0 + 0.001 * k - rng.random() * 1e-3)
    tau = 0.0
    while tau < window_s:
        tau += 0.0125
        cm.add(tau, 100.0 + 2e-6 * tau - rng.random() * 1e-3, anchor=False)
        cm.add_upper(tau, 100.0 + 2e-6 * tau + rng.random() * 1e-3)

    def old_fit():  # what _get did: lists -> arrays, the hull over every bound
        lists = [list(b) for b in (cm._anchors, cm._slope, cm._floors, cm._uppers)]
        _envelope_slope(lists[1])
        return [np.array(x, dtype=float).reshape(-1, 2) for x in lists]

    old, new = [], []
    for _ in range(fits):
        tau += 0.0125
        cm.add(tau, 100.0 + 2e-6 * tau - rng.random() * 1e-3, anchor=False)
        t0 = time.thread_time()
        old_fit()
        t1 = time.thread_time()
        cm.host(tau)  # the refit (the new bound dropped the old fit) and one stamp
        t2 = time.thread_time()
        old.append(t1 - t0)
        new.append(t2 - t1)
    return statistics.median(old), statistics.median(new)


def bench_ring_transfer(reads: int = 60) -> tuple[float, float]:
    """(old, new) CPU seconds per ring read of a full 4 s ring at 2 ms through the transport."""
    from leaf_electrometer.transport import RECV_CHUNK, VisaTransport

    signal = VirtualSignal(flapping_gap())
    inst = Virtual6517B(signal)
    inst.handle(":SYST:ZCH OFF;:SENS:FUNC 'VOLT'")
    inst.buffer = inst._format_many(np.full(2000, -1.5e-3), np.arange(2000) * 0.002, 4000)
    old, new = [], []
    with ScpiServer(inst.handle, port=0) as srv:
        t = VisaTransport(f"TCPIP::127.0.0.1::{srv.port}::SOCKET")
        session = t._inst.visalib.sessions[t._inst.session]
        for _ in range(reads):
            for size, chunk, out in ((4096, 20 * 1024, old), (RECV_CHUNK, RECV_CHUNK, new)):
                session.max_recv_size, t._inst.chunk_size = size, chunk
                t0 = time.thread_time()
                reply = t.query(":TRAC:DATA?")
                out.append(time.thread_time() - t0)
                assert reply.count("RDNG#") == 2000
        t.close()
    return statistics.median(old), statistics.median(new)


def bench_chain_code(rounds: int = 2, run_s: float = 6.0) -> tuple[float, float, float, float]:
    """(old code CPU, new code CPU [cores], old delay, new delay [s]), default settings."""
    old_cpu, new_cpu, old_d, new_d = [], [], [], []
    for _ in range(rounds):
        c, d = _chain(25, 4.0, 0.0125, False, run_s, old_code=True)
        old_cpu.append(c)
        old_d.append(d)
        c, d = _chain(25, 4.0, 0.0125, False, run_s)
        new_cpu.append(c)
        new_d.append(d)
    med = statistics.median
    return med(old_cpu), med(new_cpu), med(old_d), med(new_d)


def bench_intake() -> tuple[float, float]:
    """(per-sample, per-block) seconds for 2 s of the world's 500 Hz gap in 20-sample blocks."""
    from leaf_electrometer.gap_sources import LiveGap

    t = np.arange(0.0, 2.0, 0.002)
    g = np.abs(np.sin(t)) * 1e-3
    times = {"one": [], "block": []}
    for _ in range(5):
        live = LiveGap()
        t0 = time.perf_counter()
        for x, y in zip(t, g):
            live.push(float(x), float(y))
        times["one"].append(time.perf_counter() - t0)
        live = LiveGap()
        t0 = time.perf_counter()
        for k in range(0, t.size, 20):
            live.push_many(t[k : k + 20], g[k : k + 20])
        times["block"].append(time.perf_counter() - t0)
    return statistics.median(times["one"]), statistics.median(times["block"])


def main() -> None:
    drv, raw = bench_read()
    print(
        f"read: driver {drv:.0f} readings/s, bare pyvisa query {raw:.0f} /s, "
        f"ratio {drv / raw:.3f} (target >= 0.9)"
    )
    ours, base = bench_wave()
    print(
        f"wave: 1 M-point WORD block {ours:.1f} ms, pyvisa from_ieee_block {base:.1f} ms "
        f"(target <= 50 ms)"
    )
    msps, base_msps, extra = bench_detect()
    print(
        f"detect: {msps:.1f} M samples/s (find_peaks baseline {base_msps:.1f} M samples/s, "
        f"ratio {msps / base_msps:.2f}); events found - planted = {extra}"
    )
    strict, lenient = bench_ring_parse()
    print(
        f"ring parse: strict {strict:.0f} k readings/s, lenient baseline {lenient:.0f} k/s, "
        f"ratio {strict / lenient:.2f} (need >= 2 k readings/s)"
    )
    c_old, c_new, d_old, d_new = bench_chain()
    print(
        f"chain: CPU {c_old * 100:.1f} % of a core with the old settings, {c_new * 100:.1f} % "
        f"with the new defaults, ratio {c_old / c_new:.2f}; block delay {d_old * 1e3:.0f} ms "
        f"-> {d_new * 1e3:.0f} ms (stamp of a block's last reading to its hand-out)"
    )
    ring = bench_ring_read()
    for order, (o, n) in ring.items():
        print(
            f"ring read ({order.replace('_', ' ')}): one poll of a 4 s ring (2000 readings, 25 "
            f"new) {o * 1e3:.2f} ms CPU reading every number, {n * 1e3:.2f} ms the newest run "
            f"only, ratio {o / n:.1f}"
        )
    ring_ratio = min(o / n for o, n in ring.values())
    f_old, f_new = bench_virtual_fill()
    print(
        f"virtual fill: 50 ms polls of a 4 s ring at 2 ms, {f_old * 100:.2f} % of a core "
        f"integrating reading by reading, {f_new * 100:.2f} % batched, ratio {f_old / f_new:.1f}"
    )
    c_fit_old, c_fit_new = bench_clock_fit()
    print(
        f"clock fit: refit with 600 s of bounds {c_fit_old * 1e3:.2f} ms CPU over every bound, "
        f"{c_fit_new * 1e3:.2f} ms with the cached chunk hulls, ratio {c_fit_old / c_fit_new:.1f}"
    )
    x_old, x_new = bench_ring_transfer()
    print(
        f"ring transfer: one ring read (~94 kB) {x_old * 1e3:.2f} ms CPU in 4 kB socket reads, "
        f"{x_new * 1e3:.2f} ms in the transport's chunks, ratio {x_old / x_new:.1f}"
    )
    k_old, k_new, kd_old, kd_new = bench_chain_code()
    print(
        f"chain code: CPU {k_old * 100:.1f} % of a core with the previous code, "
        f"{k_new * 100:.1f} % with the current, ratio {k_old / k_new:.2f} (default settings; "
        f"block delay {kd_old * 1e3:.0f} ms -> {kd_new * 1e3:.0f} ms)"
    )
    one, block = bench_intake()
    print(
        f"intake: 1000 gap samples {one * 1e3:.1f} ms one by one, {block * 1e3:.2f} ms in "
        f"blocks of 20, ratio {one / block:.0f}"
    )
    print(
        f"BENCH electrometer read_ratio={drv / raw:.3f} wave_parse_ms={ours:.1f} "
        f"detect_msps={msps:.1f} ring_parse_kps={strict:.0f} "
        f"chain_cpu_ratio={c_old / c_new:.2f} chain_delay_ms={d_new * 1e3:.0f} "
        f"intake_ratio={one / block:.0f} ring_read_ratio={ring_ratio:.1f} "
        f"virtual_fill_ratio={f_old / f_new:.1f} clock_fit_ratio={c_fit_old / c_fit_new:.1f} "
        f"ring_transfer_ratio={x_old / x_new:.1f} chain_code_ratio={k_old / k_new:.2f}"
    )


if __name__ == "__main__":
    machine.announce()
    main()
