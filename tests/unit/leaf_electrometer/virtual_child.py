"""The project's virtual 6517B in a child process, with the truth of every reading it takes
(printed value -> host monotonic time), for tests that load the test process's CPU."""

from __future__ import annotations

import multiprocessing as mp


def _serve(conn) -> None:
    from leaf_electrometer.gap_sources import flapping_gap
    from leaf_electrometer.scpi_server import ScpiServer
    from leaf_electrometer.virtual_6517b import Virtual6517B
    from leaf_electrometer.virtual_signal import SignalThread, VirtualSignal

    signal = VirtualSignal(flapping_gap())
    inst = Virtual6517B(signal, seed=3)
    truth: list[tuple[float, float]] = []
    fmt = inst._format_many

    def recording(values, t_s, first):
        texts = fmt(values, t_s, first)
        # the virtual runs on monotonic
        truth.extend((float(x[:13]), t + signal.t_start) for x, t in zip(texts, t_s))
        return texts

    inst._format_many = recording  # every reading's string is made there
    thread = SignalThread(signal).start()
    srv = ScpiServer(inst.handle, port=0).start()
    conn.send(srv.port)
    while True:
        try:
            op = conn.recv()
        except EOFError:
            break
        if op == "truth":
            with inst.lock:
                conn.send(list(truth))
        else:
            conn.send(None)
            break
    srv.stop()
    thread.stop()


class VirtualChild:
    def start(self) -> VirtualChild:
        ctx = mp.get_context("spawn")
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(target=_serve, args=(child,), daemon=True)
        self._proc.start()
        if not self._conn.poll(60.0):
            raise RuntimeError("virtual 6517B child did not start")
        self.resource = f"TCPIP::127.0.0.1::{self._conn.recv()}::SOCKET"
        return self

    def truth(self) -> dict[float, float]:
        self._conn.send("truth")
        if not self._conn.poll(30.0):
            raise RuntimeError("virtual child did not answer")
        seen: dict[float, float] = {}
        dup = set()
        for v, t in self._conn.recv():
            if v in seen:
                dup.add(v)
            seen[v] = t
        return {v: t for v, t in seen.items() if v not in dup}

    def stop(self) -> None:
        try:
            self._conn.send("stop")
            self._conn.poll(10.0)
        except OSError:
            pass
        self._proc.join(timeout=5.0)
        if self._proc.is_alive():
            self._proc.kill()
