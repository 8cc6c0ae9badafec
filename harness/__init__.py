"""Co-simulation master, scenarios, campaigns and reports for the arm-controller study."""

import os as _os

# numpy's OpenBLAS threads would spin beside the FMUs' Python on a small
# machine; the harness does no large linear algebra. Set before numpy loads.
_os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

_API = ("run_scenario", "run_campaign", "load_campaign", "RunResult", "CampaignResult")
__all__ = list(_API)


def __getattr__(name):
    # The API loads numpy and fmpy only when used: `python -m harness build` stays quick.
    if name in _API:
        from . import api

        return getattr(api, name)
    raise AttributeError("module 'harness' has no attribute %r" % name)
