"""The one main() of the package's nodes: spin until Ctrl-C, bad parameters or an instrument
error exit with status 2 and the message, the node is destroyed and rclpy shut down always."""

from __future__ import annotations

import sys
from collections.abc import Callable

import rclpy
from rclpy.exceptions import InvalidParameterValueException
from rclpy.node import Node

from leaf_electrometer.errors import InstrumentError


def run_node(name: str, make: Callable[[], Node], args=None,
             errors: tuple[type[BaseException], ...] = ()) -> None:
    rclpy.init(args=args)
    node, code = None, 0
    try:
        node = make()
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else 2
    except (InvalidParameterValueException, InstrumentError, *errors) as exc:
        print(f"{name}: {exc}", file=sys.stderr)
        code = 2
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    raise SystemExit(code)
