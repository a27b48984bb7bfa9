"""A ROS 2 context of its own, its executor and spin thread, and their shutdown order.

Measured with rclpy 9.1.2 (Kilted wheels): the single-threaded executor delivers
``JointState`` at 1 kHz complete, the multi-threaded one queued and the events executor
hung, so a :class:`Session` spins one :class:`~rclpy.executors.SingleThreadedExecutor`
in one thread. Shutting an executor down while its thread spins aborted the process:
:meth:`Session.close` shuts the context down first (which wakes the spin), joins the
thread, then shuts the executor down and destroys the nodes.

Isolation: each session has its own :class:`rclpy.context.Context` with a domain id
(``ROS_DOMAIN_ID``'s role) and, unless the caller's environment says otherwise,
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` so that nothing leaves the machine.

About ``ros-wheels-bootstrapper`` (a dependency of the ``ros-rclpy`` wheel): it installs
a ``.pth`` file that, at every interpreter start in the environment, re-executes the
interpreter once with ``LD_LIBRARY_PATH`` extended by the wheels' library folders
(guarded by ``_ROS_WHEELS_BOOTSTRAP_COMPLETE``). Nothing is needed at import; rclpy
fails to load its C extensions in an interpreter started without site-packages'
``.pth`` processing (``python -S``) or embedded without it.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Iterable, Sequence
from types import TracebackType

import rclpy
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node

__all__ = ["DISCOVERY_RANGE", "Session"]

DISCOVERY_RANGE = "LOCALHOST"
"""``ROS_AUTOMATIC_DISCOVERY_RANGE`` set where the environment gives none."""

SPIN_TIMEOUT = 0.1
"""Longest wait of one ``spin_once`` [s]: how soon the thread sees a shutdown."""


class Session:
    """One context, one single-threaded executor, one spin thread.

    Use as a context manager, or call :meth:`close`::

        with Session(domain_id=42) as session:
            node = session.add(SimulatedArmNode(..., context=session.context))
            session.start()
            ...

    Args:
        domain_id: the DDS domain (0-101 on Linux for the default ports), or None
            for ``ROS_DOMAIN_ID`` / 0.
        args: command-line arguments for the context (``--ros-args ...``).
    """

    def __init__(self, domain_id: int | None = None, args: Sequence[str] | None = None) -> None:
        os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", DISCOVERY_RANGE)
        self.context = Context()
        rclpy.init(
            args=list(args) if args is not None else None,
            context=self.context,
            domain_id=None if domain_id is None else int(domain_id),
        )
        self.executor = SingleThreadedExecutor(context=self.context)
        self.nodes: list[Node] = []
        self._thread: threading.Thread | None = None
        self.errors: list[BaseException] = []

    def add(self, node: Node) -> Node:
        """Add a node (built with ``context=session.context``) to the executor.

        Args:
            node: the node.
        """
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def start(self) -> None:
        """Spin the executor in a thread (returns at once)."""
        if self._thread is not None:
            return
        self._thread = threading.Thread(target=self._spin, name="ros-spin", daemon=True)
        self._thread.start()

    def spin(self) -> None:
        """Spin in the calling thread until the context is shut down (Ctrl-C included)."""
        try:
            self._spin()
        except KeyboardInterrupt:
            pass

    def _spin(self) -> None:
        try:
            while self.context.ok():
                self.executor.spin_once(timeout_sec=SPIN_TIMEOUT)
        except ExternalShutdownException:
            pass  # the context was shut down while waiting: the normal way out
        except BaseException as error:  # a callback raised: kept for close() and tests
            if self.context.ok():  # not a publish cut short by the shutdown itself
                self.errors.append(error)

    @property
    def running(self) -> bool:
        """Whether the spin thread is alive."""
        return self._thread is not None and self._thread.is_alive()

    def close(self, timeout: float = 5.0) -> bool:
        """Shut down in the order that does not abort.

        The nodes' own threads first (a node's ``stop()``, e.g. the simulated arm's
        physics loop, which publishes), then the context (which wakes the spin), the
        spin thread, the executor, the nodes.

        Args:
            timeout: how long to wait for the spin thread [s].

        Returns:
            True if the spin thread ended within ``timeout`` [s] (or never ran).
        """
        for node in self.nodes:
            stop = getattr(node, "stop", None)
            if callable(stop):
                stop()
        if self.context.ok():
            rclpy.shutdown(context=self.context)
        joined = True
        if self._thread is not None:
            self._thread.join(timeout)
            joined = not self._thread.is_alive()
        if joined:
            self.executor.shutdown()
            for node in self.nodes:
                node.destroy_node()
            self.nodes.clear()
        return joined

    def __enter__(self) -> Session:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        value: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()


def spin_nodes(nodes: Iterable[Node], session: Session) -> None:
    """Add ``nodes`` to ``session`` and spin in this thread until shutdown or Ctrl-C."""
    for node in nodes:
        session.add(node)
    session.spin()
