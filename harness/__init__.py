"""Co-simulation master, scenarios, campaigns and reports for the arm-controller study."""

import os as _os

# numpy's OpenBLAS threads would spin beside the FMUs' Python on a small
# machine; the harness does no large linear algebra. Set before numpy loads.
_os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
