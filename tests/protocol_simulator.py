"""franka-sim, the protocol simulator the Franka tests run against, in its own virtual env.

(Not named ``franka_sim``: the model script runs from this folder, where a module of that
name would hide the simulator's own package.)

franka-sim (a server speaking the robot's network protocol on MuJoCo) pins numpy 1.26.4,
so it cannot share the tests' environment: :func:`simulator_python` finds or creates a
venv with it, :func:`start_server` runs it as a separate process on localhost.

Where the venv comes from, first match wins:

* ``CARTESIAN_LQ_FRANKA_SIM=skip``: the simulator tests are skipped (also in CI);
* ``CARTESIAN_LQ_FRANKA_SIM=PATH``: an existing venv (its folder or its python) that has
  ``franka-sim==1.1.7``;
* otherwise ``$CARTESIAN_LQ_CACHE`` (default ``~/.cache/cartesian_lq``) ``/franka-sim-1.1.7``,
  created on first use with ``python -m venv`` and ``pip install franka-sim==1.1.7``
  (from PyPI), reused afterwards.

A venv that cannot be made raises :class:`SimulatorUnavailable` with the reason; the
tests skip on it, or fail in CI (:func:`conftest.in_ci`).
"""

from __future__ import annotations

import fcntl
import json
import os
import signal
import socket
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

FRANKA_SIM = "franka-sim==1.1.7"
PORT = 1337
"""libfranka connects to this port only."""
INSTALL_TIMEOUT = 600.0
STARTUP_TIMEOUT = 120.0
MODEL_SCRIPT = Path(__file__).with_name("franka_sim_model.py")


class SimulatorUnavailable(RuntimeError):
    """franka-sim could not be found or installed (the message says why and what to do)."""


class SimulatorSkipped(RuntimeError):
    """The user asked for the simulator tests to be skipped."""


def _venv_python(path: Path) -> Path:
    return path if path.is_file() else path / "bin" / "python"


def _has_franka_sim(python: Path) -> bool:
    if not python.exists():
        return False
    probe = [str(python), "-c", "import franka_sim.health_check, franka_sim.run_server"]
    return subprocess.run(probe, capture_output=True, timeout=120).returncode == 0


def simulator_python() -> tuple[Path, float]:
    """The python of a venv with franka-sim, and the seconds spent creating it (0 if found)."""
    setting = os.environ.get("CARTESIAN_LQ_FRANKA_SIM", "").strip()
    if setting.lower() == "skip":
        raise SimulatorSkipped("CARTESIAN_LQ_FRANKA_SIM=skip")
    if setting:
        python = _venv_python(Path(setting).expanduser())
        if not _has_franka_sim(python):
            raise SimulatorUnavailable(
                f"CARTESIAN_LQ_FRANKA_SIM={setting}: no python with franka_sim at {python}"
            )
        return python, 0.0
    cache = Path(os.environ.get("CARTESIAN_LQ_CACHE", "~/.cache/cartesian_lq")).expanduser()
    venv = cache / FRANKA_SIM.replace("==", "-")
    cache.mkdir(parents=True, exist_ok=True)
    with open(cache / f"{venv.name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # one creator at a time
        python = _venv_python(venv)
        if (venv / ".complete").exists() and _has_franka_sim(python):
            return python, 0.0
        start = time.perf_counter()
        _create(venv)
        (venv / ".complete").write_text(FRANKA_SIM + "\n")
        return python, time.perf_counter() - start


def _create(venv: Path) -> None:
    how = (
        f"set CARTESIAN_LQ_FRANKA_SIM to a venv with {FRANKA_SIM} (or to 'skip'), "
        "or let pip reach PyPI"
    )
    steps = (
        [sys.executable, "-m", "venv", "--clear", str(venv)],
        [str(venv / "bin" / "python"), "-m", "pip", "install", "--quiet", FRANKA_SIM],
    )
    for command in steps:
        try:
            done = subprocess.run(command, capture_output=True, text=True, timeout=INSTALL_TIMEOUT)
        except (OSError, subprocess.TimeoutExpired) as error:
            raise SimulatorUnavailable(f"{' '.join(command[:4])}: {error}; {how}") from error
        if done.returncode != 0:
            tail = " ".join((done.stderr or done.stdout).split()[-40:])
            raise SimulatorUnavailable(
                f"'{' '.join(command[-3:])}' failed ({done.returncode}): {tail}; {how}"
            )


def build_models(python: Path, folder: Path) -> dict[str, object]:
    """Write ``fr3.urdf`` and ``fr3.xml`` into ``folder`` (see franka_sim_model.py)."""
    done = subprocess.run(
        [str(python), str(MODEL_SCRIPT), str(folder)], capture_output=True, text=True, timeout=120
    )
    if done.returncode != 0:
        raise SimulatorUnavailable(f"building the simulator's model failed: {done.stderr[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def port_in_use(port: int = PORT) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.settimeout(0.5)
        return probe.connect_ex(("127.0.0.1", port)) == 0


SESSION_GAP = 1.0
"""Seconds to leave between two client sessions: franka-sim 1.1.7 resets its state after a
client leaves, and a connection that arrives within milliseconds is dropped after the
handshake (the client then waits for ever for its first state)."""


@dataclass
class Server:
    """A running franka-sim server (its own process group) and its log file."""

    process: subprocess.Popen
    log: Path
    startup_seconds: float
    python: Path

    def ready_for_a_client(self) -> None:
        """Wait out the previous session's reset, probe the server, wait again."""
        time.sleep(SESSION_GAP)
        probe = [str(self.python), "-m", "franka_sim.health_check", "--timeout", "30"]
        env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
        subprocess.run(probe, capture_output=True, env=env, timeout=60, check=True)
        time.sleep(SESSION_GAP)

    def log_text(self) -> str:
        return self.log.read_text(errors="replace")

    def kill(self) -> None:
        """SIGKILL to the group (the watchdog's way out of a wedged test)."""
        try:
            os.killpg(self.process.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass

    def stop(self, grace: float = 20.0) -> None:
        """SIGINT to the group (the server's clean shutdown), SIGKILL after ``grace`` s."""
        if self.process.poll() is not None:
            return
        for sig, wait in ((signal.SIGINT, grace), (signal.SIGKILL, 5.0)):
            try:
                os.killpg(self.process.pid, sig)
            except ProcessLookupError:
                return
            try:
                self.process.wait(timeout=wait)
                return
            except subprocess.TimeoutExpired:
                continue


def start_server(python: Path, mjcf: Path, log: Path, *extra: str) -> Server:
    """Start the server on port 1337 with ``FR3_MJCF=mjcf``; return once its probe passes."""
    if port_in_use():
        raise RuntimeError(
            f"port {PORT} is in use: another franka-sim (or a robot bridge) is running here; "
            "stop it first (libfranka connects to port 1337 only)"
        )
    env = dict(os.environ, FR3_MJCF=str(mjcf))
    env.pop("PYTHONPATH", None)  # the server's venv, not the tests' packages
    start = time.perf_counter()
    with open(log, "w") as output:
        process = subprocess.Popen(
            [str(python), "-m", "franka_sim.run_server", "--no-gripper", *extra],
            env=env,
            stdout=output,
            stderr=subprocess.STDOUT,
            start_new_session=True,  # signals aimed at pytest do not reach it
        )
    server = Server(process, log, 0.0, python)
    probe = [str(python), "-m", "franka_sim.health_check", "--timeout", "5"]
    deadline = start + STARTUP_TIMEOUT
    while True:
        if process.poll() is not None:
            raise RuntimeError(f"franka-sim exited ({process.returncode}):\n{server.log_text()}")
        if subprocess.run(probe, capture_output=True, env=env, timeout=60).returncode == 0:
            server.startup_seconds = time.perf_counter() - start
            return server
        if time.perf_counter() > deadline:
            server.stop(5.0)
            raise RuntimeError(
                f"franka-sim not ready in {STARTUP_TIMEOUT:.0f} s:\n{server.log_text()}"
            )
