"""Transports: any VISA resource through pyvisa (pyvisa-py backend), or an object in tests.

A transport has ``write(str)``, ``query(str) -> str``, ``query_block(str) -> bytes`` (an IEEE
488.2 definite-length binary block) and ``close()``. Every failure of the link becomes an
``InstrumentError(link_lost=True)`` so that callers reconnect instead of crashing.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from leaf_electrometer.errors import InstrumentError


class Transport(Protocol):
    def write(self, command: str) -> None: ...
    def query(self, command: str) -> str: ...
    def query_block(self, command: str) -> bytes: ...
    def close(self) -> None: ...


@dataclass
class VisaOptions:
    """How to open a resource. Serial settings are applied to ``ASRL`` resources only."""

    timeout_s: float = 3.0
    read_termination: str = "\n"
    write_termination: str = "\n"
    baud_rate: int = 9600  # 6517B front-panel default per ISIS IBEX notes (§1.5)
    xonxoff: bool = False  # the 6517B supports XON/XOFF only, no hardware handshake
    backend: str = "@py"  # pyvisa-py: no vendor VISA needed for GPIB-Ethernet/serial


def parse_block(data: bytes) -> bytes:
    """Return the payload of a definite-length block ``#<n><len><payload>``."""
    if len(data) < 2 or data[:1] != b"#" or not data[1:2].isdigit() or data[1:2] == b"0":
        raise InstrumentError(f"expected an IEEE 488.2 block '#<n><length>...', got {data[:12]!r}")
    n = int(data[1:2])
    try:
        length = int(data[2 : 2 + n])
    except ValueError:
        raise InstrumentError(f"bad block length field {data[2 : 2 + n]!r}") from None
    payload = data[2 + n : 2 + n + length]
    if len(payload) != length:
        raise InstrumentError(f"block announced {length} bytes, got {len(payload)}")
    return payload


def check_resource(resource: str) -> None:
    """Refuse a malformed VISA resource string at once (fatal: retrying cannot fix it)."""
    from pyvisa import rname

    try:
        parsed = rname.parse_resource_name(resource)
    except ValueError as exc:  # rname.InvalidResourceName
        raise InstrumentError(
            f"resource={resource!r} is not a VISA resource string ({exc}); e.g. "
            "GPIB0::27::INSTR, ASRL/dev/ttyUSB0::INSTR, TCPIP::192.168.0.20::1234::SOCKET",
            fatal=True,
        ) from None
    port = getattr(parsed, "port", None)
    if port is not None and (not str(port).isdigit() or not 0 < int(port) < 65536):
        raise InstrumentError(
            f"resource={resource!r}: port {port!r} is not a number in 1..65535", fatal=True
        )


RECV_CHUNK = 1 << 18  # bytes per socket read: a whole 4 s ring read of the defaults


class VisaTransport:
    """A pyvisa resource, e.g. ``GPIB0::27::INSTR``, ``ASRL/dev/ttyUSB0::INSTR``,
    ``TCPIP::192.168.0.20::1234::SOCKET`` (GPIB-Ethernet or serial-Ethernet adapter)."""

    def __init__(self, resource: str, options: VisaOptions | None = None) -> None:
        import pyvisa  # imported here so that the parser and tests without VISA stay light

        self.resource = resource
        self.options = options or VisaOptions()
        self._errors: tuple[type[BaseException], ...] = (
            pyvisa.errors.VisaIOError,
            OSError,
            EOFError,
        )
        check_resource(resource)
        try:
            self._rm = pyvisa.ResourceManager(self.options.backend)
            inst = self._rm.open_resource(resource)
        except (pyvisa.errors.Error, OSError) as exc:
            # nothing answers (yet): an instrument being switched on, an adapter rebooting
            raise InstrumentError(
                f"cannot open VISA resource {resource!r}: {exc}", link_lost=True
            ) from exc
        except ValueError as exc:
            # a backend library missing (PySerial, linux-gpib): retrying cannot help
            raise InstrumentError(
                f"cannot open VISA resource {resource!r}: {' '.join(str(exc).split())}", fatal=True
            ) from exc
        inst.timeout = int(self.options.timeout_s * 1000)
        inst.read_termination = self.options.read_termination
        inst.write_termination = self.options.write_termination
        if resource.upper().startswith("TCPIP"):
            import socket

            # pyvisa-py leaves Nagle on and its VI_ATTR_TCPIP_NODELAY setter raises
            # UnknownAttribute (pyvisa-py 0.8): a write after a write then waits for the peer's
            # delayed ACK (~40 ms on Linux), smearing trigger timing. Set it on the socket.
            session = inst.visalib.sessions.get(inst.session)
            sock = getattr(session, "interface", None)
            if isinstance(sock, socket.socket):
                sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_KEEPALIVE, 1)
            # pyvisa-py's socket session takes 4 kB per recv and scans all it holds for the
            # terminator after each, in reads of the resource's chunk_size (20 kB): a ring read
            # of the defaults (~94 kB) cost 0.3 ms CPU, 0.12 ms in larger chunks. Only how the
            # same bytes come off the socket changes (a reply still ends at the terminator)
            if isinstance(getattr(session, "max_recv_size", None), int):
                session.max_recv_size = max(session.max_recv_size, RECV_CHUNK)
            inst.chunk_size = max(inst.chunk_size, RECV_CHUNK)
        if resource.upper().startswith("ASRL"):
            from pyvisa import constants

            inst.baud_rate = self.options.baud_rate
            if self.options.xonxoff:
                inst.flow_control = constants.ControlFlow.xon_xoff
        self._inst = inst

    def _fail(self, what: str, exc: BaseException) -> InstrumentError:
        return InstrumentError(
            f"link to {self.resource} failed during {what!r}: {exc}", link_lost=True
        )

    def write(self, command: str) -> None:
        try:
            self._inst.write(command)
        except self._errors as exc:
            raise self._fail(command, exc) from exc

    def query(self, command: str) -> str:
        try:
            reply = self._inst.query(command)
        except self._errors as exc:
            raise self._fail(command, exc) from exc
        return reply

    def query_block(self, command: str) -> bytes:
        try:
            self._inst.write(command)
            head = bytes(self._inst.read_bytes(2, break_on_termchar=False))
            if head[:1] != b"#" or not head[1:2].isdigit():
                raise InstrumentError(f"reply to {command!r} is not a binary block: {head!r}")
            n = int(head[1:2])
            length = int(bytes(self._inst.read_bytes(n, break_on_termchar=False)))
            payload = bytes(self._inst.read_bytes(length, break_on_termchar=False))
            # the block is followed by the read terminator; consume it to keep the stream aligned
            if self.options.read_termination:
                self._inst.read_bytes(len(self.options.read_termination), break_on_termchar=False)
        except self._errors as exc:
            raise self._fail(command, exc) from exc
        return payload

    def close(self) -> None:
        try:
            self._inst.close()
            self._rm.close()
        except Exception:  # noqa: BLE001 - closing a dead link must never raise
            pass


def open_transport(resource: str, options: VisaOptions | None = None) -> VisaTransport:
    """Open a VISA resource string; the only place the drivers learn about pyvisa."""
    return VisaTransport(resource, options)
