"""The chain table an arm FMU ships: arm_chain.json beside this module in the FMU's private package.

harness.fmus.build writes the table there (chain_table.dumps) when it builds an arm's FMUs; the
arm plant and controller modules read it at import, so an arm FMU is one class built from data
(plant_fmu.arm.plant_class, controller_fmus.arm_smc) and a new arm needs no new source file.
In the source tree there is no such file: there the factories take a table as an argument.
"""

import os

from . import chain_table

__all__ = ["FILE", "path", "shipped"]

FILE = "arm_chain.json"


def path():
    """Where an arm FMU's table is: this module's folder (its private package's plant_fmu/)."""
    return os.path.join(os.path.dirname(os.path.abspath(__file__)), FILE)


def shipped():
    """The chain table this FMU was built with (checked)."""
    return chain_table.load(path())
