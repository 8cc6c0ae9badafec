"""A bug planted in a campaign's workers: a run of the SFC (its files hold Sfc.fmu) raises
RuntimeError in the worker, as a bug of the harness would; every other run is untouched.

A test puts this folder first on the PYTHONPATH of the `python -m harness campaign` it starts
(tests/test_cli.py, fixture `worker_bug`): Python imports sitecustomize at the start of that
process and of every worker process the campaign spawns.
"""

from harness.studies import worker

_stage_files = worker._stage_files


def _stage_files_with_a_bug(files, payloads):
    if "Sfc.fmu" in files:
        raise RuntimeError("a bug in the worker (tests/support/worker_bug)")
    return _stage_files(files, payloads)


worker._stage_files = _stage_files_with_a_bug
