"""An independent, stricter Keithley 6517B emulator for the tests (stdlib + numpy only).

Written apart from leaf_electrometer's virtual 6517B and sharing none of its code or
assumptions: its own SCPI handling (long/short mnemonics, an error queue, undefined headers
answered with -113 and no reply), its own line format (CRLF, the manual's element order), its
own clock (an offset and a drift against the host's monotonic clock), its own signal (charge
steps of a known size with a raised-cosine rise, not a TENG circuit), and faults on request:
readings cut short on the wire, link drops, jittered and stalled replies, zero check turned on
at the "front panel", another model's identity. Buffers: fill-and-stop (NEXT) numbered from 0
per run, and continuous (ALWays) into a ring whose :TRAC:DATA? comes back in memory order (not
oldest first), numbered on from the :INIT.

It runs in a child process (``Emulator.start``) so that a CPU-hogging thread in the test
process delays only the driver, as a real instrument would not share the host's GIL; the test
talks to it over a pipe for the truth (host time of every reading) and to inject faults.
"""

from __future__ import annotations

import bisect
import math
import multiprocessing as mp
import random
import socket
import threading
import time
from dataclasses import dataclass, field

IDN_6517B = "KEITHLEY INSTRUMENTS INC.,MODEL 6517B,4123456,A13/700x"
UNITS = {"VOLT": "VDC", "CURR": "ADC", "CHAR": "COUL", "RES": "OHM"}
LONG = {
    "SENSE": "SENS",
    "FUNCTION": "FUNC",
    "SYSTEM": "SYST",
    "TRACE": "TRAC",
    "TRIGGER": "TRIG",
    "FORMAT": "FORM",
    "ELEMENTS": "ELEM",
    "POINTS": "POIN",
    "ACTUAL": "ACT",
    "CONTROL": "CONT",
    "SOURCE": "SOUR",
    "TIMER": "TIM",
    "COUNT": "COUN",
    "INITIATE": "INIT",
    "ABORT": "ABOR",
    "FETCH": "FETC",
    "CLEAR": "CLE",
    "CHARGE": "CHAR",
    "CURRENT": "CURR",
    "VOLTAGE": "VOLT",
    "RANGE": "RANG",
    "ERROR": "ERR",
    "TSTAMP": "TST",
    "RELATIVE": "REL",
    "RESET": "RES",
    "DISCHARGE": "ADIS",
    "AUTO": "AUTO",
    "UPPER": "UPP",
    "DATA": "DATA",
    "FEED": "FEED",
    "ZCHECK": "ZCH",
    "ZCORRECT": "ZCOR",
    "ACQUIRE": "ACQ",
    "READ": "READ",
    "DELAY": "DEL",
}


def _norm(header: str) -> str:
    parts = [p for p in header.upper().strip(":").split(":") if p]
    out = [LONG.get(p, p) for p in parts]
    if out and out[0] == "SENS":
        out = out[1:]  # [:SENSe] is optional
    return ":".join(p for p in out if p != "UPP")


@dataclass
class Config:
    idn: str = IDN_6517B
    drift: float = 60e-6  # instrument clock runs this much fast [s/s]
    offset_s: float = 1234.5  # instrument time at host monotonic 0 ... plus start
    noise_c: float = 2e-12
    step_c: float = 0.9e-9  # charge moved per contact
    rise_s: float = 0.004  # raised-cosine rise of each step
    rate_hz: float = 6.0
    truncate_every: int = 0  # cut every n-th reading of a :TRAC:DATA? reply short
    jitter_s: float = 0.0  # each reply is sent after uniform(0, jitter_s)
    stall_p: float = 0.0  # ... and with this probability after 20 ms more
    pause_s: float = 0.0  # the next reply only after this long (then 0 again)
    seed: int = 7


@dataclass
class State:
    zch: bool = True  # zero check is on at power-up
    func: str = "VOLT"
    elements: tuple = ("READ", "STAT", "UNIT", "TST", "RNUM")
    trig_source: str = "IMM"
    timer: float = 0.1
    count: float = 1.0
    points: int = 100
    feed_cont: str = "NEV"
    errors: list = field(default_factory=list)


class Instrument:
    def __init__(self, cfg: Config) -> None:
        self.cfg = cfg
        self.m0 = time.monotonic()
        self.s = State()
        self.lock = threading.RLock()
        self.rng = random.Random(cfg.seed)
        self.tst_zero = 0.0
        self.arm: tuple[float, float, int] | None = None  # (tau first, period, count)
        self.taken = 0  # readings of the current arm stored so far
        self.ring: list[str | None] = []
        self.ring_pos = 0
        self.rnum = 0
        self.truth: list[tuple[float, float]] = []  # (value, host monotonic)
        # contact times on the instrument clock: ~rate_hz, jittered, alternating sign
        r = random.Random(cfg.seed + 1)
        t, sign, self.steps = 0.3, -1.0, []
        while t < 3600.0:
            self.steps.append((t, sign))
            t += 0.5 / cfg.rate_hz * r.uniform(0.7, 1.3)
            sign = -sign
        self.step_t = [tk for tk, _ in self.steps]

    # --- clock and signal -----------------------------------------------------------------
    def tau(self) -> float:
        return (time.monotonic() - self.m0) * (1.0 + self.cfg.drift) + self.cfg.offset_s

    def host_of(self, tau: float) -> float:
        return self.m0 + (tau - self.cfg.offset_s) / (1.0 + self.cfg.drift)

    def charge(self, tau: float) -> float:
        t = tau - self.cfg.offset_s
        k = bisect.bisect_right(self.step_t, t)  # steps begun by t (signs alternate -, +)
        if k == 0:
            return 0.0
        tk, sign = self.steps[k - 1]
        before = -self.cfg.step_c if (k - 1) % 2 else 0.0  # level before step k-1
        x = min((t - tk) / self.cfg.rise_s, 1.0)
        return before + sign * self.cfg.step_c * (0.5 - 0.5 * math.cos(math.pi * x))

    def contacts(self) -> list[tuple[float, float, float]]:
        """(host monotonic of the step's start, host of its end, signed charge)."""
        return [
            (
                self.host_of(tk + self.cfg.offset_s),
                self.host_of(tk + self.cfg.offset_s + self.cfg.rise_s),
                sign * self.cfg.step_c,
            )
            for tk, sign in self.steps
        ]

    def reading(self, tau: float, number: int) -> str:
        if self.s.zch:
            value, status = 9.91e37, "Z"
        else:
            value = self.charge(tau) + self.rng.gauss(0.0, self.cfg.noise_c)
            status = "N"
            self.truth.append((float(f"{value:+.6E}"), self.host_of(tau)))
        el = self.s.elements
        out = (
            f"{value:+.6E}"
            + (status if "STAT" in el else "")
            + (UNITS[self.s.func] if "UNIT" in el else "")
        )
        fields = [out]
        if "TST" in el:
            fields.append(f"{tau - self.tst_zero:+016.3f}secs")
        if "RNUM" in el:
            fields.append(f"{number:+06d}RDNG#")
        return ",".join(fields)

    # --- buffer ---------------------------------------------------------------------------
    def fill(self) -> None:
        if self.arm is None:
            return
        tau0, period, count = self.arm
        now = self.tau()
        while self.taken < count:
            tk = tau0 + self.taken * period
            if tk > now:
                return
            text = None
            if self.s.feed_cont == "NEXT":
                if self.taken < self.s.points:
                    text = self.reading(tk, self.taken)
                    self.ring.append(text)
            elif self.s.feed_cont == "ALW":
                text = self.reading(tk, self.rnum)
                self.ring[self.ring_pos] = text
                self.ring_pos = (self.ring_pos + 1) % self.s.points
                self.rnum += 1
            self.taken += 1
            self.latest = text
        self.arm = None

    def data(self) -> str:
        self.fill()
        items = [x for x in self.ring if x is not None]
        cut = self.cfg.truncate_every
        if cut:
            items = [
                x if (k + 1) % cut else x.split(",")[0] + ",+0000" for k, x in enumerate(items)
            ]
        return ",".join(items)

    # --- SCPI -----------------------------------------------------------------------------
    def handle(self, line: str) -> str | None:
        with self.lock:
            replies = []
            for part in line.split(";"):
                part = part.strip()
                if not part:
                    continue
                head, _, arg = part.partition(" ")
                try:
                    r = self.one(head, arg.strip())
                except KeyError:
                    self.s.errors.append('-113,"Undefined header"')
                    continue
                except ValueError:
                    self.s.errors.append('-224,"Illegal parameter value"')
                    continue
                if r is not None:
                    replies.append(r)
            return ";".join(replies) if replies else None

    def one(self, head: str, arg: str) -> str | None:  # noqa: C901 - a dispatch table
        q = head.endswith("?")
        h = head.rstrip("?").upper()
        if h.startswith("*"):
            if h == "*IDN" and q:
                return self.cfg.idn
            if h == "*CLS":
                self.s.errors.clear()
                return None
            if h == "*RST":
                self.s = State()
                return None
            raise KeyError(h)
        key = _norm(h)
        s = self.s
        if key == "SYST:ERR" and q:
            return s.errors.pop(0) if s.errors else '+0,"No error"'
        if key == "SYST:ZCH":
            if q:
                return "1" if s.zch else "0"
            s.zch = arg.upper() in ("ON", "1")
            return None
        if key in (
            "SYST:ZCOR",
            "SYST:ZCOR:ACQ",
            "CHAR:ADIS",
            "CHAR:NPLC",
            "CHAR:RANG",
            "CHAR:RANG:AUTO",
            "CURR:NPLC",
            "CURR:RANG",
            "CURR:RANG:AUTO",
            "VOLT:NPLC",
            "VOLT:RANG",
            "VOLT:RANG:AUTO",
            "TRIG:DEL",
            "TRAC:FEED",
            "FORM:DATA",
        ):
            if key.endswith("RANG") and not q and float(arg) > 2.1e-6 and "CHAR" in key:
                raise ValueError(arg)
            return None if not q else "0"
        if key == "FUNC":
            if q:
                return f'"{s.func}"'
            name = arg.strip("'\"").upper()[:4]
            if name not in UNITS:
                raise ValueError(arg)
            s.func = name
            return None
        if key == "FORM:ELEM":
            s.elements = tuple(a.strip().upper()[:4] for a in arg.split(","))
            return None
        if key == "SYST:TST:REL:RES":
            self.tst_zero = self.tau()
            return None
        if key == "SYST:RNUM:RES":
            self.rnum = 0
            return None
        if key == "TRIG:SOUR":
            s.trig_source = arg.upper()[:3]
            return None
        if key == "TRIG:TIM":
            s.timer = float(arg)
            return None
        if key == "TRIG:COUN":
            s.count = math.inf if arg.upper().startswith("INF") else float(arg)
            return None
        if key == "TRAC:POIN":
            if q:
                return str(s.points)
            s.points = int(float(arg))
            s.feed_cont = "NEV"
            return None
        if key == "TRAC:POIN:ACT" and q:
            self.fill()
            return str(sum(x is not None for x in self.ring))
        if key == "TRAC:CLE":
            self.ring, self.ring_pos = [], 0
            s.feed_cont = "NEV"
            return None
        if key == "TRAC:FEED:CONT":
            v = arg.upper()
            s.feed_cont = next(
                (m for m in ("NEXT", "NEV", "ALW", "PRET") if v.startswith(m)), None
            )
            if s.feed_cont is None:
                raise ValueError(arg)
            if s.feed_cont == "ALW":
                self.ring, self.ring_pos = [None] * s.points, 0
            return None
        if key == "TRAC:DATA" and q:
            return self.data()
        if key == "ABOR":
            self.fill()
            self.arm = None
            return None
        if key == "INIT":
            count = s.count if s.trig_source == "TIM" else 1
            self.arm = (self.tau(), s.timer if s.trig_source == "TIM" else 0.0, count)
            self.taken, self.rnum = 0, 0
            return None
        if key in ("READ", "FETC") and q:
            if key == "FETC" and getattr(self, "latest", None) is not None:
                self.fill()
                return self.latest  # the newest stored reading, nothing triggered
            if self.arm is not None:
                self.s.errors.append('-213,"Init ignored"')
                return None
            return self.reading(self.tau(), 0)
        raise KeyError(key)


def _serve(conn, cfg: Config) -> None:
    inst = Instrument(cfg)
    cfg = inst.cfg  # the one the pipe's "set" changes
    srv = socket.socket()
    srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    srv.bind(("127.0.0.1", 0))
    srv.listen(4)
    clients: list[socket.socket] = []
    state = {"accept": True}

    def client(sock: socket.socket) -> None:
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        buf = b""
        rng = random.Random(cfg.seed + 2)
        while True:
            try:
                chunk = sock.recv(65536)
            except OSError:
                return
            if not chunk:
                return
            buf += chunk
            while b"\n" in buf:
                raw, buf = buf.split(b"\n", 1)
                reply = inst.handle(raw.decode("ascii", "replace").strip())
                if reply is None:
                    continue
                if cfg.jitter_s:
                    time.sleep(rng.uniform(0.0, cfg.jitter_s))
                if cfg.stall_p and rng.random() < cfg.stall_p:
                    time.sleep(0.02)
                if inst.cfg.pause_s:
                    pause, inst.cfg.pause_s = inst.cfg.pause_s, 0.0
                    time.sleep(pause)
                try:
                    sock.sendall(reply.encode("ascii") + b"\r\n")
                except OSError:
                    return

    def accept() -> None:
        while True:
            try:
                sock, _ = srv.accept()
            except OSError:
                return
            if not state["accept"]:
                sock.close()
                continue
            clients.append(sock)
            threading.Thread(target=client, args=(sock,), daemon=True).start()

    threading.Thread(target=accept, daemon=True).start()
    conn.send(srv.getsockname()[1])
    while True:
        try:
            msg = conn.recv()
        except EOFError:
            return
        op = msg[0]
        with inst.lock:
            if op == "stop":
                conn.send(None)
                return
            if op == "truth":
                conn.send(list(inst.truth))
            elif op == "contacts":
                conn.send(inst.contacts())
            elif op == "set":
                setattr(inst.s if hasattr(inst.s, msg[1]) else inst.cfg, msg[1], msg[2])
                conn.send(None)
            elif op == "drop":
                state["accept"] = not msg[1]  # refuse new connections for a while, too
                for c in clients:
                    try:
                        c.shutdown(socket.SHUT_RDWR)
                    except OSError:
                        pass
                clients.clear()
                conn.send(None)
            elif op == "accept":
                state["accept"] = True
                conn.send(None)


class Emulator:
    """The emulator in a child process; ``resource`` is its VISA resource string."""

    def __init__(self, **kwargs) -> None:
        self.cfg = Config(**kwargs)

    def start(self) -> Emulator:
        ctx = mp.get_context("spawn")
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(target=_serve, args=(child, self.cfg), daemon=True)
        self._proc.start()
        if not self._conn.poll(30.0):
            raise RuntimeError("strict 6517B emulator did not start")
        self.port = self._conn.recv()
        self.resource = f"TCPIP::127.0.0.1::{self.port}::SOCKET"
        return self

    def _ask(self, *msg):
        self._conn.send(msg)
        if not self._conn.poll(30.0):
            raise RuntimeError(f"emulator did not answer {msg[0]!r}")
        return self._conn.recv()

    def truth(self) -> dict[float, float]:
        """printed value -> host monotonic time of every valid reading taken (unique only)."""
        seen: dict[float, float] = {}
        dup = set()
        for v, t in self._ask("truth"):
            if v in seen:
                dup.add(v)
            seen[v] = t
        return {v: t for v, t in seen.items() if v not in dup}

    def contacts(self):
        return self._ask("contacts")

    def set(self, name: str, value) -> None:
        self._ask("set", name, value)

    def drop(self, refuse: bool = False) -> None:
        self._ask("drop", refuse)

    def stop(self) -> None:
        try:
            self._ask("stop")
        except (RuntimeError, OSError, EOFError):
            pass
        self._proc.join(timeout=5.0)
        if self._proc.is_alive():
            self._proc.kill()
