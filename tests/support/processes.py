"""Whether a process is still there, for tests that check a worker process was ended."""

import os
import time


def alive(pid):
    """True while a process of that id exists (a zombie counts until reaped)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def gone(pid, timeout=5.0):
    """True once the process has gone, waiting up to timeout s."""
    deadline = time.monotonic() + timeout
    while alive(pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    return not alive(pid)
