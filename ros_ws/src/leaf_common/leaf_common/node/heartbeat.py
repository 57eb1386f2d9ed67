"""heartbeat: the plumbing node every package ships (``ros2 run <pkg> heartbeat``).

Publishes leaf_interfaces/Heartbeat on ``~/heartbeat`` and a status on /diagnostics at
``rate_hz``. One implementation; each package's ``heartbeat`` executable points here and the
package is the folder the executable was installed in (``lib/<pkg>/heartbeat``), so the node is
``/<pkg>_heartbeat`` as before.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from rclpy.node import Node

from leaf_common.node import qos
from leaf_common.node.diagnostics import Diagnostics
from leaf_common.node.main import run_node
from leaf_common.node.params import declare_params
from leaf_common.node.spec import Param, ParamTable
from leaf_interfaces.msg import Heartbeat

PARAMS = {"rate_hz": Param(2.0, "heartbeat rate [Hz]", 0.1, 100.0, dynamic=True)}


def package_of(executable: str) -> str:
    """``.../lib/leaf_sim/heartbeat`` -> ``leaf_sim``; anything else is leaf_common's."""
    parent = Path(executable).parent
    return parent.name if parent.parent.name == "lib" else "leaf_common"


class HeartbeatNode(Node):
    def __init__(self, package: str) -> None:
        super().__init__(f"{package}_heartbeat")
        self.package = package
        self.p = declare_params(
            self, ParamTable(self.get_name(), PARAMS), on_change=self._restart_timer
        )
        self._pub = self.create_publisher(Heartbeat, "~/heartbeat", qos.STATUS)
        self._diag = Diagnostics(self, package)
        self._t0 = time.monotonic()
        self._count = 0
        self._timer = self.create_timer(1.0 / self.p["rate_hz"], self._beat)

    def _restart_timer(self, changes: dict) -> None:
        self._timer.cancel()
        self.destroy_timer(self._timer)
        self._timer = self.create_timer(1.0 / self.p["rate_hz"], self._beat)

    def _beat(self) -> None:
        self._count += 1
        msg = Heartbeat()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.node_name = self.get_fully_qualified_name()
        msg.package = self.package
        msg.count = self._count
        msg.uptime_s = time.monotonic() - self._t0
        self._pub.publish(msg)
        self._diag.publish("ok", "alive", {"count": self._count}, stamp=msg.header.stamp)


def main(args: list[str] | None = None) -> None:
    package = package_of(sys.argv[0])
    raise SystemExit(run_node(lambda: HeartbeatNode(package), args, name=f"{package}_heartbeat"))


if __name__ == "__main__":
    main()
