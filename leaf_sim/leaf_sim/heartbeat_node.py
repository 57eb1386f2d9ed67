"""Heartbeat node of leaf_sim: proves the plumbing (build, ros2 run, topics, diagnostics).

Publishes `leaf_interfaces/Heartbeat` on `~/heartbeat` and a `diagnostic_msgs/DiagnosticArray`
on `/diagnostics` at `rate_hz`.
"""

import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, SetParametersResult
from rclpy.node import Node

from leaf_interfaces.msg import Heartbeat


class HeartbeatNode(Node):
    def __init__(self) -> None:
        super().__init__('leaf_sim_heartbeat')
        self.declare_parameter('rate_hz', 2.0, ParameterDescriptor(
            description='heartbeat rate [Hz]',
            floating_point_range=[FloatingPointRange(from_value=0.1, to_value=100.0)]))
        self.add_on_set_parameters_callback(self._check)
        self._pub = self.create_publisher(Heartbeat, '~/heartbeat', 10)
        self._diag = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self._t0 = time.monotonic()
        self._count = 0
        self._timer = self.create_timer(1.0 / self.get_parameter('rate_hz').value, self._beat)

    def _check(self, params):
        for p in params:
            if p.name == 'rate_hz' and not 0.1 <= float(p.value) <= 100.0:
                return SetParametersResult(
                    successful=False, reason=f'rate_hz={p.value} is outside 0.1..100 Hz')
        return SetParametersResult(successful=True)

    def _beat(self) -> None:
        self._count += 1
        msg = Heartbeat()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.node_name = self.get_fully_qualified_name()
        msg.package = 'leaf_sim'
        msg.count = self._count
        msg.uptime_s = time.monotonic() - self._t0
        self._pub.publish(msg)
        status = DiagnosticStatus(level=DiagnosticStatus.OK, name=msg.node_name,
                                  message='alive', hardware_id='leaf_sim')
        status.values = [KeyValue(key='count', value=str(self._count))]
        self._diag.publish(DiagnosticArray(header=msg.header, status=[status]))


def main(args=None) -> None:
    rclpy.init(args=args)
    node = HeartbeatNode()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
