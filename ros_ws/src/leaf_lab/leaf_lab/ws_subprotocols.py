"""Serve the Foxglove WebSocket protocol under both of its subprotocol names.

foxglove-sdk (0.30) accepts only ``foxglove.sdk.v1``; older Foxglove builds, Lichtblick and other
clients offer only ``foxglove.websocket.v1`` and get HTTP 400. The two are the same protocol under
two names (foxglove/ws-protocol; Lichtblick PR #819 adds the new name beside the old one), so
``SubprotocolFront`` accepts either on the user's port and relays every frame, unchanged, to the
SDK's server on a private loopback port, speaking ``foxglove.sdk.v1`` there. A client offering
neither still gets 400, as from the SDK. No rclpy here.
"""

from __future__ import annotations

import http
import threading

from websockets.exceptions import ConnectionClosed, InvalidHandshake
from websockets.sync.client import connect
from websockets.sync.server import ServerConnection, serve

UPSTREAM = "foxglove.sdk.v1"
SUBPROTOCOLS = (UPSTREAM, "foxglove.websocket.v1")  # preferred first


def offered(headers) -> list[str]:
    return [
        p.strip()
        for h in headers.get_all("Sec-WebSocket-Protocol")
        for p in h.split(",")
        if p.strip()
    ]


class SubprotocolFront:
    """A WebSocket server on ``host:port`` (0 = any free port, then ``.port``) relaying to
    ``upstream_url``."""

    def __init__(self, host: str, port: int, upstream_url: str) -> None:
        self._upstream = upstream_url
        self._server = serve(
            self._handle,
            host,
            port,
            subprotocols=list(SUBPROTOCOLS),
            process_request=self._check_request,
            compression=None,
            max_size=None,
            server_header=None,
        )
        self.port = self._server.socket.getsockname()[1]
        self._thread = threading.Thread(
            target=self._server.serve_forever, name="foxglove-front", daemon=True
        )

    def start(self) -> SubprotocolFront:
        self._thread.start()
        return self

    def stop(self) -> None:
        self._server.shutdown()
        self._thread.join(5.0)

    @staticmethod
    def _check_request(connection: ServerConnection, request):
        if not set(offered(request.headers)) & set(SUBPROTOCOLS):
            return connection.respond(
                http.HTTPStatus.BAD_REQUEST, f"expected subprotocol {' or '.join(SUBPROTOCOLS)}\n"
            )
        return None

    def _handle(self, client: ServerConnection) -> None:
        try:
            upstream = connect(
                self._upstream,
                subprotocols=[UPSTREAM],
                compression=None,
                max_size=None,
                open_timeout=10,
            )
        except (OSError, InvalidHandshake, TimeoutError):
            client.close(1011, "live_view: the Foxglove server is not available")
            return
        with upstream:
            back = threading.Thread(target=_pump, args=(upstream, client), daemon=True)
            back.start()
            _pump(client, upstream)
            back.join(5.0)


def _pump(src, dst) -> None:
    """Every frame (text or binary) from src to dst until either side closes."""
    try:
        for frame in src:
            dst.send(frame)
    except ConnectionClosed:
        pass
    finally:
        dst.close()
