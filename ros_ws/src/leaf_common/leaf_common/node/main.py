"""``run_node``: the one main() of every Leafwind node.

- rclpy is initialised without its signal handlers; SIGINT and SIGTERM (a terminal's Ctrl-C,
  a launcher's stop, ``kill``) end the spin between callbacks -- never inside one -- so a node
  stops with exit code 0 and no KeyboardInterrupt / ExternalShutdownException traceback;
- then the node's ``on_shutdown()`` runs (stop threads, write summaries, close files); a second
  signal during it is noted on stderr and otherwise ignored, so what must be written is
  finished (SIGKILL remains the way to abandon it);
- a refused parameter (``ParamError``) or an error of the node's subsystem (``errors``) ends
  the node with one line on stderr, ``<node>: <message>``, and exit code 2; anything else is a
  bug: its traceback goes to stderr and the exit code is 1;
- a callback may end the node with ``raise SystemExit(code)`` (a finished offline run: 0), and
  so may ``on_shutdown`` (a file that could not be closed completely: 1);
- exceptions listed in ``reraise`` are raised again after the shutdown, for a caller that
  reports them in its own words (``ros2 bag record: error: ...``).
- the node runs the executor of its ``executor`` parameter (every node has it; default
  events, rclpy's EventsExecutor: leaf_common/node/spin.py says what it does and does not),
  unless ``run_node(executor=...)`` names one.

A signal during construction (a node waiting for a file or compiling kernels) stops it too.
"""

from __future__ import annotations

import signal
import sys
import traceback
from collections.abc import Callable

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from leaf_common.errors import CommonError
from leaf_common.node.spin import Turn, executor_kind, make_executor

__all__ = ["executor_kind", "main_of", "make_executor", "run_node"]

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class _Stop:
    """Our SIGINT/SIGTERM handler: interrupts construction, ends the spin, then only notes."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.phase = "starting"
        self.requested = False
        self.previous = {}
        for sig in SIGNALS:
            try:
                # installed even if the parent ignores SIGINT (a shell's background job)
                self.previous[sig] = signal.signal(sig, self._handle)
            except ValueError:  # not the main thread (a test calling main in a thread)
                pass

    def _handle(self, signum, frame) -> None:
        if self.phase == "starting":
            self.requested = True
            raise KeyboardInterrupt
        if self.phase == "running":
            self.requested = True
            return
        print(
            f"{self.name}: {signal.Signals(signum).name} during shutdown: finishing what "
            "must be written first",
            file=sys.stderr,
            flush=True,
        )

    def restore(self) -> None:
        for sig, handler in self.previous.items():
            signal.signal(sig, handler)


def run_node(
    factory: Callable[[], Node],
    args: list[str] | None = None,
    *,
    name: str,
    errors: tuple[type[BaseException], ...] = (),
    executor: str | Callable[[Node], str] | None = None,
    reraise: tuple[type[BaseException], ...] = (),
) -> int:
    """Build the node with ``factory()``, spin until a signal or SystemExit, shut it down;
    returns the exit code (0 stopped, 2 refused input, 1 bug). The executor is the node's
    ``executor`` parameter (``executor_kind``); ``executor`` overrides it (a name or a
    function of the node)."""
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = _Stop(name)
    node, ex, turn, code, pending = None, None, None, 0, None
    try:
        node = factory()
        ex = make_executor(executor_kind(node, executor), node.context)
        ex.add_node(node)
        turn = Turn(ex, node)
        stop.phase = "running"
        while not stop.requested and node.context.ok():
            turn()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except reraise as exc:
        pending = exc
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
        if isinstance(exc.code, str):
            print(f"{name}: {exc.code}", file=sys.stderr, flush=True)
    except (CommonError, *errors) as exc:
        print(f"{name}: {exc}", file=sys.stderr, flush=True)
        code = 2
    except Exception:
        traceback.print_exc()
        code = 1
    finally:
        stop.phase = "stopping"
        if turn is not None:
            turn.stop_guarding()
        code = _shutdown(name, node, ex, errors) or code
        stop.restore()
    if pending is not None:
        raise pending
    return code


def _shutdown(name: str, node: Node | None, ex, errors) -> int:
    code = 0
    if node is not None:
        hook = getattr(node, "on_shutdown", None)
        try:
            if hook is not None:
                hook()
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else 1
        except (CommonError, *errors) as exc:
            print(f"{name}: {exc}", file=sys.stderr, flush=True)
            code = 2
        except Exception:
            traceback.print_exc()
            code = 1
        if ex is not None:
            ex.shutdown(timeout_sec=1.0)
        node.destroy_node()
    rclpy.try_shutdown()
    return code


def main_of(factory: Callable[[], Node], name: str, **kw) -> Callable[..., None]:
    """A console_scripts ``main(args=None)`` for ``factory`` (exits with run_node's code)."""

    def main(args: list[str] | None = None) -> None:
        raise SystemExit(run_node(factory, args, name=name, **kw))

    return main
