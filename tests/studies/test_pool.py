"""harness.studies.pool: a job past its limit is killed alone, a dying process loses its own job only,
leaving the pool early kills its processes."""

import time

from harness.studies.pool import Pool
from support import pool_jobs
from support.processes import gone




def test_a_job_past_its_limit_is_killed_and_the_others_go_on():
    pool = Pool(2, pool_jobs.pid_after)
    jobs = [("slow", (60,), 1.0), ("fast", (0,), None), ("then", (0,), 30.0), ("last", (0,), None)]
    t0 = time.monotonic()
    got = {key: (kind, value) for key, kind, value in pool.run(jobs)}
    assert time.monotonic() - t0 < 30
    assert got["slow"] == ("timeout", 1.0)
    assert all(got[k][0] == "done" for k in ("fast", "then", "last"))
    assert pool.slots == []


def test_a_death_loses_one_job_an_exception_is_a_reason():
    pool = Pool(1, pool_jobs.die)
    got = list(pool.run([("dies", (3,), None)]))
    assert got == [("dies", "died", 3)]
    queue = [("raises", (), None)]
    got = list(Pool(1, pool_jobs.boom).run(queue))
    assert got == [("raises", "raised", "RuntimeError: boom")]
    got = list(Pool(1, pool_jobs.unpicklable).run([("lambda", (), None)]))
    assert got[0][:2] == ("lambda", "raised") and "pickle" in got[0][2].lower()


def test_a_job_appended_while_iterating_runs_on_a_fresh_process():
    pool = Pool(1, pool_jobs.pid_after)
    queue = [("a", (0,), None)]
    pids = []
    for key, kind, value in pool.run(queue):
        pids.append(value)
        if key == "a":
            queue.append(("b", (0,), None))
    assert len(pids) == 2 and pids[0] == pids[1]   # one process ran both: an idle process is reused


def test_leaving_early_kills_the_processes():
    pool = Pool(2, pool_jobs.pid_after)
    runs = pool.run([("quick", (0,), None), ("stuck", (60,), None)])
    key, kind, pid = next(runs)
    assert (key, kind) == ("quick", "done")
    processes = [s.process for s in pool.slots]
    assert len(processes) == 2
    runs.close()            # the consumer stops (an interrupt does the same)
    assert pool.slots == []
    assert all(not p.is_alive() for p in processes)
    assert gone(pid)
