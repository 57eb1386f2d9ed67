"""A line-based SCPI socket server on loopback (what a GPIB/serial-Ethernet adapter looks like).

Hand-written on ``socketserver`` rather than pyvisa-sim: pyvisa-sim replies from fixed tables and
cannot produce time-varying readings, a trigger/buffer state or computed blocks (notes §3.1).
Commands end with LF (a CR before it is ignored); each reply is sent with LF.
"""

from __future__ import annotations

import socket
import socketserver
import threading
from collections.abc import Callable

Handler = Callable[[str], "str | bytes | None"]


class _Conn(socketserver.StreamRequestHandler):
    def setup(self) -> None:
        super().setup()
        self.request.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        with self.server.lock:  # type: ignore[attr-defined]
            self.server.clients.add(self.request)  # type: ignore[attr-defined]

    def handle(self) -> None:
        handler: Handler = self.server.handler  # type: ignore[attr-defined]
        while True:
            try:
                raw = self.rfile.readline()
            except OSError:
                return
            if not raw:
                return
            line = raw.decode("ascii", "replace").strip()
            if not line:
                continue
            reply = handler(line)
            if reply is None:
                continue
            data = reply if isinstance(reply, bytes) else reply.encode("ascii")
            try:
                self.wfile.write(data + b"\n")
            except OSError:
                return

    def finish(self) -> None:
        with self.server.lock:  # type: ignore[attr-defined]
            self.server.clients.discard(self.request)  # type: ignore[attr-defined]
        try:
            super().finish()
        except OSError:
            pass


class _Server(socketserver.ThreadingTCPServer):
    allow_reuse_address = True
    daemon_threads = True


class ScpiServer:
    """Serve ``handler`` on 127.0.0.1:``port`` (0 picks a free port; see ``.port``)."""

    def __init__(self, handler: Handler, port: int = 5025, host: str = "127.0.0.1") -> None:
        self._srv = _Server((host, port), _Conn)
        self._srv.handler = handler  # type: ignore[attr-defined]
        self._srv.clients = set()  # type: ignore[attr-defined]
        self._srv.lock = threading.Lock()  # type: ignore[attr-defined]
        self.port = self._srv.server_address[1]
        self._thread = threading.Thread(
            target=self._srv.serve_forever, name="scpi-server", daemon=True
        )

    def start(self) -> ScpiServer:
        self._thread.start()
        return self

    def drop_clients(self) -> int:
        """Cut every open connection (what a pulled cable or an adapter reset does)."""
        with self._srv.lock:  # type: ignore[attr-defined]
            clients = list(self._srv.clients)  # type: ignore[attr-defined]
        for sock in clients:
            try:
                sock.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
        return len(clients)

    def stop(self) -> None:
        self.drop_clients()
        self._srv.shutdown()
        self._srv.server_close()
        self._thread.join(timeout=2.0)

    def __enter__(self) -> ScpiServer:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()
