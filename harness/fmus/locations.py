"""Where the sources are and where the build writes: the FMU folder of a checkout or of an install.

The sources (`plant_fmu/`, `controller_fmus/`, `harness/`) are wherever the
package is: a checkout, or site-packages after `pip install`. The FMU folder
is chosen once per process (output_root): `build --out DIR` (use_output),
else $ARMCOSIM_FMUS, else a checkout's own fmus/, else fmus/ in the current
folder. Never site-packages: a user does not look there, and on a system or
read-only install may not write there. The FMI 3.0 FMUs go into its fmi3/;
what the build compiles (the native stepping loop, the FMUs' binaries) into
a checkout's build/, else the FMU folder's build/.
"""

import os
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]  # harness/fmus/locations.py -> the sources: a checkout, or site-packages
ENV = "ARMCOSIM_FMUS"


class LocationError(ValueError):
    """The FMU folder cannot be written, or holds no FMUs (one line)."""


def is_checkout(root=ROOT):
    """Whether the sources are the project's checkout (its pyproject.toml beside the packages), not an install."""
    try:
        return 'name = "arm-cosim"' in (Path(root) / "pyproject.toml").read_text()
    except OSError:
        return False


def resolve(out=None, env=None, root=ROOT):
    """The FMU folder: `out`, else $ARMCOSIM_FMUS, else a checkout's fmus/, else ./fmus/ (absolute)."""
    given = out or (os.environ if env is None else env).get(ENV)
    if not given and is_checkout(root):
        return Path(root) / "fmus"
    return Path(given or "fmus").expanduser().resolve()   # a relative one from the current folder


_output = None   # this process's FMU folder, once resolved


def output_root():
    """The folder every FMU is built into and looked up in (the FMI 3.0 ones in its fmi3/)."""
    global _output
    if _output is None:
        _output = resolve()
    return _output


def use_output(folder):
    """Build into and look up FMUs in `folder` from now on (`build --out`, a campaign's workers)."""
    global _output
    _output = resolve(out=folder)
    return _output


def build_dir():
    """Where the build compiles what it needs beside the FMUs: a checkout's build/, else build/ in the FMU folder."""
    out = output_root()
    return ROOT / "build" if out == ROOT / "fmus" and is_checkout() else out / "build"


def native_dir():
    """Where the native stepping loop is built: build_dir()'s native/."""
    return build_dir() / "native"


def child_env():
    """os.environ for a child process that must find this process's FMU folder whatever its cwd."""
    return dict(os.environ, **{ENV: str(output_root())})


def shown(path, root=ROOT):
    """A built file as the build prints it: relative to the current folder, else to root, else absolute."""
    for base in (Path.cwd(), Path(root)):
        try:
            return Path(path).relative_to(base).as_posix()
        except ValueError:
            pass
    return str(path)


def missing(what):
    """One line: `what` (e.g. "no FMUs in DIR") and how to build the FMUs where they are looked for."""
    out = output_root()
    if out == ROOT / "fmus" and is_checkout():
        return "%s: run `python -m harness build`" % what
    return ("%s: run `python -m harness build --out %s`, or set %s to the folder the FMUs were built into"
            % (what, out, ENV))


def writable():
    """The FMU folder, created and checked writable; LocationError naming it if it is not."""
    out = output_root()
    try:
        out.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".write-test-", dir=out)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise LocationError("cannot write the FMUs to %s (%s): give a folder you can write, `python -m harness "
                            "build --out DIR`, and set %s=DIR for the other commands"
                            % (out, exc.strerror or exc, ENV)) from None
    return out
