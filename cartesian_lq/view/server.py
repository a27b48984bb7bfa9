"""A meshcat server of the viewer's own, whose output goes to a log file.

A server whose stdout/stderr pipe nobody reads blocks after many browser disconnects:
:func:`start_server` sends its output to a file, and the server (the script
:mod:`cartesian_lq.view._server_process`) exits with the Python process that started it.
"""

from __future__ import annotations

import atexit
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import zmq

from .._checks import positive_float
from ..errors import CartesianLQError

__all__ = ["MeshcatServer", "ViewerConnectionError", "check_server", "start_server"]

SERVER_SCRIPT = Path(__file__).with_name("_server_process.py")
"""The script the server process runs (meshcat's server, exiting with its parent)."""


class ViewerConnectionError(CartesianLQError, ConnectionError):
    """No meshcat server answers at the given ``zmq_url``, or the server did not start."""


@dataclass
class MeshcatServer:
    """A meshcat server process started by :func:`start_server`.

    Attributes:
        process: the server process.
        zmq_url: where Python clients connect (``tcp://127.0.0.1:6000``...).
        web_url: the page a browser opens (``http://127.0.0.1:7000/static/``...).
        log_file: the file receiving the server's stdout and stderr.
    """

    process: subprocess.Popen
    zmq_url: str
    web_url: str
    log_file: Path

    @property
    def running(self) -> bool:
        """Whether the process is still alive."""
        return self.process.poll() is None

    def stop(self, timeout: float = 5.0) -> None:
        """Terminate the server process (kill it if it does not exit in ``timeout`` [s]).

        Args:
            timeout: how long to wait for the process to exit before killing it [s].
        """
        if self.process.poll() is not None:
            return
        self.process.terminate()
        try:
            self.process.wait(timeout)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()


def start_server(log_file: str | Path | None = None, *, timeout: float = 30.0) -> MeshcatServer:
    """Start a local meshcat server whose output goes to ``log_file``.

    The server listens on the first free ZMQ port from 6000 and web port from 7000, and
    exits when this Python process exits.

    Args:
        log_file: file for the server's stdout and stderr; default a new temporary file.
        timeout: how long to wait for the server to report its URLs [s].

    Raises:
        ViewerConnectionError: the server exited or did not report its URLs in time.
    """
    timeout = positive_float("timeout", timeout)
    if log_file is None:
        handle, name = tempfile.mkstemp(prefix="meshcat-server-", suffix=".log")
        os.close(handle)
        log_path = Path(name)
    else:
        log_path = Path(log_file)
        log_path.parent.mkdir(parents=True, exist_ok=True)
    with log_path.open("wb") as log:
        process = subprocess.Popen(
            [sys.executable, "-u", str(SERVER_SCRIPT), str(os.getpid())],
            stdout=log,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            start_new_session=True,
        )
    deadline = time.monotonic() + timeout
    urls: dict[str, str] = {}
    while time.monotonic() < deadline:
        for line in log_path.read_text(errors="replace").splitlines():
            key, sep, value = line.strip().partition("=")
            if sep and key in ("zmq_url", "web_url"):
                urls[key] = value
        if len(urls) == 2:
            server = MeshcatServer(process, urls["zmq_url"], urls["web_url"], log_path)
            atexit.register(server.stop)
            return server
        if process.poll() is not None:
            break
        time.sleep(0.05)
    if process.poll() is None:
        process.kill()
        process.wait()
    tail = log_path.read_text(errors="replace")[-2000:]
    raise ViewerConnectionError(
        f"the meshcat server did not report its URLs within {timeout:g} s "
        f"(exit code {process.poll()}); its log {log_path} ends with:\n{tail}"
    )


def check_server(zmq_url: str, timeout: float) -> None:
    """Raise :class:`ViewerConnectionError` unless a meshcat server answers at ``zmq_url``.

    Args:
        zmq_url: the server's ZMQ address (``tcp://127.0.0.1:6000``...).
        timeout: how long to wait for its answer [s].
    """
    context: Any = zmq.Context.instance()
    socket = context.socket(zmq.REQ)
    socket.setsockopt(zmq.LINGER, 0)
    socket.setsockopt(zmq.RCVTIMEO, int(1000 * timeout))
    try:
        socket.connect(zmq_url)
        socket.send(b"url")
        socket.recv()
    except zmq.ZMQError as error:
        raise ViewerConnectionError(
            f"no meshcat server answered at {zmq_url!r} within {timeout:g} s ({error}); "
            "start one with `meshcat-server` or pass zmq_url=None"
        ) from error
    finally:
        socket.close()
