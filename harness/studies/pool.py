"""A pool of worker processes for the local backend: one task at a time each, a wall-time limit per task.

Unlike concurrent.futures' pool, the client knows which process runs which
task and since when, so it can end one task alone: a task past its limit
has its process killed (SIGKILL: an FMU that hangs in doStep never returns
to Python, so no thread or signal inside the process can stop it) and
replaced; a process that dies mid-task loses that task only. Every other
task goes on. Closing the pool (at the end, on an interrupt, or when the
consumer stops) kills whatever still runs.

The processes are spawned (multiprocessing's "spawn" context: a fresh
interpreter, no copy of the client's loaded FMUs) and call
`initializer(*initargs)` once, then `function(*args)` per task.
"""

import multiprocessing
import time
from multiprocessing.connection import wait


def _serve(conn, function, initializer, initargs):
    """A worker process's loop: receive (key, args), send (key, True, value) or (key, False, reason)."""
    if initializer is not None:
        initializer(*initargs)
    while True:
        try:
            msg = conn.recv()
        except EOFError:  # the client is gone
            return
        if msg is None:
            return
        key, args = msg
        try:
            reply = (key, True, function(*args))
        except Exception as exc:
            reply = (key, False, "%s: %s" % (type(exc).__name__, exc))
        try:
            conn.send(reply)
        except Exception as exc:  # e.g. a value that cannot be pickled
            conn.send((key, False, "%s: %s" % (type(exc).__name__, exc)))


class _Slot:
    """One worker process, its end of the pipe, and the task it runs (None when idle)."""

    def __init__(self, ctx, function, initializer, initargs):
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(target=_serve, args=(child, function, initializer, initargs), daemon=True)
        self.process.start()
        child.close()
        self.key = self.limit = self.deadline = None

    def start(self, key, args, limit):
        self.conn.send((key, args))
        self.key, self.limit = key, limit
        self.deadline = None if limit is None else time.monotonic() + limit

    def kill(self):
        if self.process.is_alive():
            self.process.kill()
        self.process.join(5)
        self.conn.close()

    def stop(self):
        """Ask an idle process to exit (its exit handlers run); False if it cannot be asked."""
        try:
            self.conn.send(None)
        except OSError:
            return False
        return True


class Pool:
    """`size` worker processes running `function` on tasks; see `run`."""

    def __init__(self, size, function, initializer=None, initargs=()):
        self.size = size
        self.args = (function, initializer, initargs)
        self.ctx = multiprocessing.get_context("spawn")
        self.slots = []

    def run(self, queue):
        """queue: a list of jobs (key, args, limit in s or None), started in its order; the consumer
        may append to it while it iterates (a job to run again).

        Yields (key, kind, value), kind one of "done" (value: the function's
        result), "raised" (value: "Type: message" of its exception or of
        sending its result back), "timeout" (value: the limit; the process
        was killed) or "died" (value: the process's exit code). Each job
        started yields once. When every job is done the processes are told to
        exit; if the generator is left early (an interrupt, the consumer
        stopped) they are killed.
        """
        finished = False
        try:
            while queue or any(s.key is not None for s in self.slots):
                self._fill(queue)
                yield from self._collect()
            finished = True
        finally:
            self.close(graceful=finished)

    def _fill(self, queue):
        """Start queued jobs on idle slots, spawning processes up to `size`."""
        for slot in [s for s in self.slots if s.key is None and not s.process.is_alive()]:
            self._replace(slot, None)  # died while idle: nothing lost, spawn another
        while queue:
            slot = next((s for s in self.slots if s.key is None), None)
            if slot is None:
                if len(self.slots) >= self.size:
                    return
                slot = _Slot(self.ctx, *self.args)
                self.slots.append(slot)
            key, args, limit = queue.pop(0)
            slot.start(key, args, limit)

    def _collect(self):
        """Wait for a result, a death or the nearest deadline; yield what ended."""
        busy = [s for s in self.slots if s.key is not None]
        deadlines = [s.deadline for s in busy if s.deadline is not None]
        timeout = None if not deadlines else max(0.0, min(deadlines) - time.monotonic())
        ready = set(wait([s.conn for s in busy] + [s.process.sentinel for s in busy], timeout))
        for slot in busy:
            if slot.conn in ready or slot.conn.poll():
                try:
                    key, ok, value = slot.conn.recv()
                except (EOFError, OSError):  # died while sending
                    yield self._replace(slot, "died")
                    continue
                slot.key = slot.deadline = None
                yield key, "done" if ok else "raised", value
            elif slot.process.sentinel in ready:
                yield self._replace(slot, "died")
            elif slot.deadline is not None and time.monotonic() >= slot.deadline:
                yield self._replace(slot, "timeout", slot.limit)

    def _replace(self, slot, kind, value=None):
        """Kill a slot's process (hung, or already dead) and drop it: the next _fill spawns anew."""
        key = slot.key
        slot.kill()
        self.slots.remove(slot)
        return key, kind, slot.process.exitcode if value is None else value

    def close(self, graceful=False, grace=5.0):
        """End every process: asked to exit if graceful (killed after `grace` s), else killed now."""
        if graceful:
            asked = [s for s in self.slots if s.key is None and s.stop()]
            deadline = time.monotonic() + grace
            for slot in asked:
                slot.process.join(max(0.0, deadline - time.monotonic()))
        for slot in self.slots:
            slot.kill()
        self.slots = []
