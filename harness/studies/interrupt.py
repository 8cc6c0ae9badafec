"""A campaign stopped by SIGINT (Ctrl-C) or SIGTERM: the exceptions, and what the closing line says.

The client turns SIGTERM into an exception in its main thread while its runs run
(`sigterm_raises`), as Python does SIGINT (KeyboardInterrupt); either ends the
backend's runs in flight (their worker processes killed, their files never
written: a run's folder appears only complete) and leaves what finished. The
exit code is 128 + the signal's number, as a shell reports a process the
signal ended: 130 (SIGINT), 143 (SIGTERM).
"""

import contextlib
import signal
import threading


class Terminated(BaseException):
    """SIGTERM arrived (raised by the handler of `sigterm_raises`); a BaseException, as
    KeyboardInterrupt, so that no `except Exception` takes it for a run's failure."""


@contextlib.contextmanager
def sigterm_raises():
    """Within: SIGTERM raises Terminated in the main thread (elsewhere: nothing changes)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise Terminated()

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


class Interrupted(BaseException):
    """A campaign stopped by a signal, after its summaries were written for what finished.

    counts: results.count_statuses of the folder after the stop; finished:
    how many runs this campaign wrote before the stop.
    """

    def __init__(self, signum, out, counts, finished):
        self.signum, self.out, self.counts, self.finished = signum, out, counts, finished
        self.exit_code = 128 + signum
        super().__init__(self.message())

    def message(self):
        c = self.counts
        done = c["runs"] - c["missing"]
        return ("interrupted by %s: kept %d of %d runs in %s (%d ok, %d failed, %d error; %d finished now) and "
                "summary.csv; the runs in flight were stopped and discarded; the same command with --resume "
                "runs the %d missing" % (signal.Signals(self.signum).name, done, c["runs"], self.out, c["ok"],
                                         c["failed"], c["error"], self.finished, c["missing"]))
