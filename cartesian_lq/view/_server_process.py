"""The meshcat server's process: meshcat's own server, which exits with its parent.

:func:`cartesian_lq.view.server.start_server` runs this file as a script, by its path,
with the parent's process id as its one argument, so that the server starts without
importing the library. The server exits when the process that started it is gone, even
if that process was killed and could not run its ``atexit`` handlers.
"""

import os
import sys
import threading
import time

PARENT_POLL_PERIOD = 0.5
"""How often the server looks whether its parent is still alive [s]."""


def _exit_with(parent: int) -> None:
    """Exit this process as soon as its parent is no longer ``parent``."""
    while os.getppid() == parent:
        time.sleep(PARENT_POLL_PERIOD)
    os._exit(0)


def main() -> None:
    """Watch the parent named by ``sys.argv[1]`` and run meshcat's server."""
    parent = int(sys.argv[1])
    # Run by path, the script's folder heads sys.path: its sibling modules (server,
    # viewer...) must not shadow what meshcat's server imports.
    if sys.path and os.path.abspath(sys.path[0]) == os.path.dirname(os.path.abspath(__file__)):
        del sys.path[0]
    threading.Thread(target=_exit_with, args=(parent,), daemon=True).start()
    sys.argv = [sys.argv[0]]  # meshcat's main parses the command line: give it none
    from meshcat.servers.zmqserver import main as serve

    serve()


if __name__ == "__main__":
    main()
