"""Where a campaign's runs execute: a local process pool, or an existing Dask cluster.

Both call harness.studies.worker.run_task(task, payloads) in a worker process and
hand back its result (the run's files as bytes) to the client, which alone
writes DIR. run() yields (run id, result, error) once per task: result is
None and error a one-line reason when the infrastructure lost the run
(a worker process that kept dying, a run past its wall-time limit), which
is not the run's own failure.

Local: harness.studies.pool (spawned processes, sized to os.cpu_count()
or --jobs, one run at a time each); the client writes the campaign's
snapshot of the FMU bytes to a temp folder once and each task reads them
from there (an FMU rebuilt during the campaign does not leak into it). A
run past its limit has its process killed and replaced; a worker that
dies loses its own run only, which runs again on a fresh process, at most
MAX_ATTEMPTS times.

Dask: dask.distributed.Client(address). Each file is a task of its own
whose value is the file's bytes (sent to the scheduler once), passed to
each run's task, which stages them in a local temp folder, so a worker
needs only the package installed. A worker that dies loses nothing the
scheduler cannot compute again (scattered data it could not: see
DaskBackend.run): it re-runs the tasks the worker held or was running on
another worker (distributed's allowed-failures, 3 by default). Each run is
submitted with retries (an exception in the task); a run the cluster
cancels all the same is submitted again, at most MAX_ATTEMPTS times in all.
Run workers with one thread each (`dask worker ADDRESS --nthreads 1
--nworkers N`): the FMUs run Python code under the GIL, so threads in one
process do not run in parallel.
"""

import os
import secrets
import signal
import sys
from pathlib import Path

MAX_ATTEMPTS = 3


def timed_out(limit):
    """The reason of a run stopped at its wall-time limit (s)."""
    return "timed out after %g s" % limit


def make(jobs=None, scheduler=None):
    if scheduler:
        return DaskBackend(scheduler)
    return LocalBackend(jobs)


def _leave_worker():
    """A pool worker's last exit handler where pythonfmu's own FMU libraries may be loaded
    (harness.fmus.process.pythonfmu_binaries_loaded: a build without a C compiler): flush, then os._exit,
    past their exit-time double free, which can abort a worker as its pool shuts down. atexit runs
    handlers last in, first out: those registered after this one (the FMU folder's removal) have run;
    before it is only multiprocessing's own exit function, which the process has already run when it
    returned. With the project's loader, the worker ends as any process."""
    from ..fmus.process import pythonfmu_binaries_loaded

    if not pythonfmu_binaries_loaded():
        return
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except Exception:
            pass
    os._exit(0)


def init_worker(work_dir=None, fmus=None):
    import atexit

    atexit.register(_leave_worker)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the client decides what an interrupt stops
    if fmus is not None:  # the client's FMU folder (its native loop), whatever this process would resolve
        from ..fmus import locations
        locations.use_output(fmus)
    if work_dir is not None:
        from .worker import use_work_dir
        use_work_dir(work_dir)
    if sys.platform.startswith("linux"):
        try:  # die with the client, even if it is SIGKILLed
            import ctypes
            ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass


class LocalBackend:
    def __init__(self, jobs=None):
        if jobs is not None and jobs < 1:
            raise ValueError("--jobs must be at least 1")
        self.jobs = jobs or os.cpu_count() or 1

    def describe(self):
        return "local process pool, %d worker(s)" % self.jobs

    def run(self, tasks, files, work_dir=None, limits=None):
        """files: sha256 -> bytes. Local workers read them from a snapshot folder of this client,
        DIR/.work-*/ (with their staging and FMU extraction folders), removed at the end.
        limits: run id -> wall-time limit in s (none: no limit)."""
        import shutil
        import tempfile

        work = Path(tempfile.mkdtemp(prefix=".work-", dir=None if work_dir is None else Path(work_dir).resolve()))
        try:
            payloads = {}
            for sha, data in files.items():
                (work / sha).write_bytes(data)
                payloads[sha] = ("path", str(work / sha))
            yield from self._run(tasks, payloads, str(work), limits or {})
        finally:
            shutil.rmtree(work, ignore_errors=True)

    def _run(self, tasks, payloads, work, limits):
        from .pool import Pool
        from .worker import run_task

        attempts = {t["id"]: 1 for t in tasks}
        by_id = {t["id"]: t for t in tasks}

        def job(t):
            return t["id"], (t, {sha: payloads[sha] for sha in set(t["files"].values())}), limits.get(t["id"])

        queue = [job(t) for t in tasks]
        from ..fmus.locations import output_root

        pool = Pool(min(self.jobs, len(tasks)) or 1, run_task, initializer=init_worker,
                    initargs=(work, str(output_root())))
        for run_id, kind, value in pool.run(queue):
            if kind == "done":
                yield run_id, value, None
            elif kind == "timeout":
                yield run_id, None, timed_out(value)
            elif kind == "raised":  # e.g. a result that cannot be sent back
                yield run_id, None, value
            elif attempts[run_id] >= MAX_ATTEMPTS:
                yield run_id, None, ("the worker process died %d times running it (a crash in an FMU?)"
                                     % attempts[run_id])
            else:  # a lost worker: the run again, on a fresh process
                attempts[run_id] += 1
                queue.append(job(by_id[run_id]))


def _executing_keys(dask_worker):
    """On a Dask worker (Client.run): the keys of the tasks its threads execute now."""
    return [ts.key for ts in dask_worker.state.executing]


class _DaskWatch:
    """Runs on a Dask cluster past their wall-time limit, seen from the client.

    Every POLL_S the client asks each worker what it executes; a run is timed
    from the first time it is seen executing (so it gets its limit plus up to
    POLL_S). A run past its limit is cancelled, then its worker restarted by
    its nanny (a hung FMU holds the worker's thread, which nothing in the
    process can stop); the scheduler reschedules what else that worker held.
    A worker without a nanny is removed from the cluster instead, and its
    process may stay, hung, until whoever started it ends it.
    """

    POLL_S = 1.0
    RESTART_TIMEOUT_S = 60

    def __init__(self, client, limits):
        self.client, self.limits = client, limits
        self.started = {}   # key -> time.monotonic() first seen executing
        self.next_poll = 0.0

    def completed(self, pending, futures):
        """(future, task, None) per future of `pending` (a distributed.as_completed) as it completes,
        (future, task, limit) per run stopped at its limit; futures: key -> (future, task) of the
        runs still out, popped as they come (a run stopped at its limit comes again, cancelled,
        with task None)."""
        import time

        while not pending.is_empty():
            if pending.has_ready():
                fut = next(pending)
                yield fut, futures.pop(fut.key, (None, None))[1], None
                continue
            for key, worker in self._overdue(futures):
                fut, t = futures.pop(key)
                fut.cancel()  # first: a run the scheduler still holds would be rescheduled, to hang again
                self._restart(worker)
                yield fut, t, self.limits[t["id"]]
            time.sleep(0.05)

    def _overdue(self, futures):
        import time

        now = time.monotonic()
        if not self.limits or now < self.next_poll:
            return []
        self.next_poll = now + self.POLL_S
        try:
            executing = self.client.run(_executing_keys, on_error="ignore")
        except Exception:  # a worker going away mid-call: ask again next time
            return []
        late = []
        for worker, keys in executing.items():
            for key in keys:
                if key in futures:
                    limit = self.limits.get(futures[key][1]["id"])
                    if limit is not None and now - self.started.setdefault(key, now) >= limit:
                        late.append((key, worker))
        return late

    def _restart(self, worker):
        try:
            self.client.restart_workers([worker], timeout=self.RESTART_TIMEOUT_S, raise_for_error=False)
        except Exception:  # the worker went away by itself: nothing left to stop
            pass


class DaskBackend:
    FILE_PRIORITY = 2 ** 62  # before any run (a run's priority is its step count)

    @staticmethod
    def _file(data):
        """The value of a file's task: the file's bytes (see run)."""
        return data

    def __init__(self, address, retries=2, connect_timeout="10s", worker_timeout=120):
        self.address = address
        self.retries = retries
        self.connect_timeout = connect_timeout
        self.worker_timeout = worker_timeout

    def describe(self):
        return "Dask cluster at %s" % self.address

    def run(self, tasks, files, work_dir=None, limits=None):
        """Each file is a task of its own whose value is its bytes (_file), not scattered data.

        Scattered data cannot be recomputed: the scheduler's Active Memory Manager
        (on by default) drops the replicas of a scattered key down to the
        workers its waiting tasks need, so a dying worker can hold the only
        copy, and its loss cancels every run that needs the file ("lost
        dependencies"). A task's value is recomputed from the task (the
        scheduler keeps its bytes, once per file): a dying worker costs a
        recomputation, and the scheduler re-runs the runs it held or was
        running on another worker.
        """
        from distributed import Client, as_completed
        from distributed.client import FutureCancelledError

        from .campaign_file import CampaignError
        from .worker import run_task

        try:
            client = Client(self.address, timeout=self.connect_timeout, set_as_default=False)
        except (OSError, TimeoutError) as exc:
            raise CampaignError("cannot connect to the Dask scheduler at %s: %s" % (self.address, exc)) from None
        try:
            try:
                client.wait_for_workers(1, timeout=self.worker_timeout)
            except TimeoutError:
                raise CampaignError("the Dask scheduler at %s has no workers (waited %s s)"
                                    % (self.address, self.worker_timeout)) from None
            tag = secrets.token_hex(4)
            stored, stores, futures, attempts = {}, {}, {}, {}

            def store(sha):
                stores[sha] = stores.get(sha, 0) + 1
                stored[sha] = client.submit(self._file, files[sha], pure=False, priority=self.FILE_PRIORITY,
                                            key="armcosim-%s-file-%s-%d" % (tag, sha[:16], stores[sha]))

            def submit(t):
                attempts[t["id"]] = attempts.get(t["id"], 0) + 1
                for sha in set(t["files"].values()):
                    if sha not in stored or stored[sha].status == "cancelled":
                        store(sha)
                payloads = {sha: stored[sha] for sha in set(t["files"].values())}
                fut = client.submit(run_task, t, payloads, pure=False, retries=self.retries, priority=t["steps"],
                                    key="armcosim-%s-%s-%d" % (tag, t["id"], attempts[t["id"]]))
                futures[fut.key] = (fut, t)
                return fut

            pending = as_completed([submit(t) for t in tasks], loop=client.loop)
            watch = _DaskWatch(client, limits or {})
            for fut, t, limit in watch.completed(pending, futures):
                if t is None:  # a run stopped at its limit, now delivered as cancelled
                    continue
                if limit is not None:  # stopped at its limit: cancelled, its worker restarted
                    yield t["id"], None, timed_out(limit)
                    continue
                try:
                    result, reason = fut.result(), None
                except FutureCancelledError as exc:
                    # Not a worker's death (the scheduler re-runs those): something outside this
                    # client released the run or its files (a scheduler restart, another client
                    # cancelling): submit it again, with its files if they went too.
                    result, reason = None, "%s: %s" % (type(exc).__name__, exc)
                    if attempts[t["id"]] < MAX_ATTEMPTS:
                        fut.release()
                        pending.add(submit(t))
                        continue
                except Exception as exc:  # run_task reports a failing run itself: this is the infrastructure
                    result, reason = None, "%s: %s" % (type(exc).__name__, exc)
                fut.release()
                if reason is None:
                    yield t["id"], result, None
                else:
                    yield t["id"], None, "lost on the Dask cluster: %s" % reason
        finally:
            client.close()
