"""`python -m harness`: the command line."""
from .cli import main
from .fmi import exit_process

try:
    code = main()
except SystemExit as exc:  # argparse's usage errors and --help
    code = exc.code
exit_process(code)  # past pythonfmu's exit-time double free (see harness.fmi.exit_process)
