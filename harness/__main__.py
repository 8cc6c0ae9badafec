"""`python -m harness`: the command line (the same as the `arm-cosim` console script)."""
from .cli import console

console()
