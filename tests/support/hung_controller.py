"""A test FMU: the CV-SMC whose doStep never returns from t = HANG_AT on, as a hung FMU.

Built by tests/support/hung_campaign.py with the project's builder; it ships
like a controller FMU, so it is plain Python (the standard library and the
controller packages only). When it starts hanging it writes a file
`hung.<pid>` in the current folder (a campaign's workers share the client's),
so that a test knows the run is in flight and which process to watch.
"""

import os
import time

from controller_fmus.cv_smc import CvSmc

HANG_AT = 0.005   # s of simulated time


class HungCvSmc(CvSmc):
    """The CV-SMC, hanging in doStep from t = HANG_AT on."""

    description = "The CV-SMC, whose doStep never returns from t = 5 ms on (a test FMU)."

    def do_step(self, current_time, step_size):
        if current_time >= HANG_AT:
            with open("hung.%d" % os.getpid(), "w") as f:
                f.write("%r\n" % current_time)
            while True:
                time.sleep(3600)
        return super().do_step(current_time, step_size)
