"""A crash planted in a campaign's workers: the first run of regulation/ideal/sfc kills its worker
process mid-task (os._exit), once in all (a marker file says it happened); every other run, and
that run's next attempt, are untouched.

tests/studies/test_dask.py puts this folder first on the PYTHONPATH of the Dask workers it
starts, and the marker's path in WORKER_CRASH_MARKER: Python imports sitecustomize at the start
of each worker process (a nanny's restarted one too).
"""

import os
import socket
from pathlib import Path

from harness.studies import worker

CRASH_RUN = "regulation/ideal/sfc"
_run_task = worker._run_task


def _run_task_crashing_once(task, payloads):
    marker = os.environ.get("WORKER_CRASH_MARKER")
    if task["id"] == CRASH_RUN and marker and not os.path.exists(marker):
        Path(marker).write_text("%s:%d\n" % (socket.gethostname(), os.getpid()))
        os._exit(17)
    return _run_task(task, payloads)


worker._run_task = _run_task_crashing_once
