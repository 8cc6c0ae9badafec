"""The small campaign the campaign, Dask and report tests share: four controllers and a diverging PID."""


def small_campaign(stop, problems=("regulation",), store_decimation=5):
    """Campaign TOML text: the thesis's ideal variant, runs of `stop` seconds."""
    return """
name = "small"
description = "four controllers and a diverging PID, %(stop)s s"
problems = [%(problems)s]
variants = ["ideal"]
controllers = ["cv_smc", "rv_smc", "sfc", "pid", "pid_unstable"]
set = ["simulation.stop=%(stop)s"]
store_decimation = %(dec)d

[controller.pid_unstable]       # positive feedback on joint 1: diverges within a few ms
from = "pid"
set = ["controller.Kp1=-1e6"]
""" % {"stop": stop, "problems": ", ".join('"%s"' % p for p in problems), "dec": store_decimation}
