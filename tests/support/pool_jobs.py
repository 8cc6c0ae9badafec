"""Functions for harness.studies.pool's tests, importable by its spawned worker processes."""

import os
import time


def pid_after(seconds):
    """Sleep, then return this process's id."""
    time.sleep(seconds)
    return os.getpid()


def die(code):
    os._exit(code)


def boom():
    raise RuntimeError("boom")


def unpicklable():
    return lambda: None
