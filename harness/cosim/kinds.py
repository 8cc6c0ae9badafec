"""Kinds of value and the one-line refusal of a value that is not of its kind.

Below both the engine (harness.cosim.model_info types FMU parameters with
them) and the study's scenario schema (harness.core.schema, which re-exports
them): a refusal reads `[section] key = <value as TOML> must be <what>`.
"""

import dataclasses
import math
import re

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")  # a TOML key that needs no quotes


# --- kinds of value ------------------------------------------------------------

def is_number(value):
    """A finite int or float (a bool is not a number here, whatever Python says)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:  # an int too large for a float
        return False


def is_integer(value):
    """An int, not a bool."""
    return isinstance(value, int) and not isinstance(value, bool)


@dataclasses.dataclass(frozen=True)
class Kind:
    """A kind of value: its test and what the refusal says it must be."""

    must: str
    test: object  # value -> bool

    def problem(self, value):
        """The refusal's predicate ("must be ...") for value, or None if value is of this kind."""
        return None if self.test(value) else "must be " + self.must


@dataclasses.dataclass(frozen=True)
class Choice:
    """One of a fixed set of strings."""

    options: tuple

    def problem(self, value):
        """The refusal's predicate ("is not ...") for value, or None if it is one of the options."""
        if isinstance(value, str) and value in self.options:
            return None
        return "is not " + alternatives(self.options)


def alternatives(options):
    """'a or b', or 'one of a, b, c'."""
    if len(options) == 2:
        return "%s or %s" % tuple(options)
    return "one of " + ", ".join(options)


NUMBER = Kind("a finite number", is_number)
POSITIVE = Kind("positive (a finite number > 0)", lambda v: is_number(v) and v > 0)
NON_NEGATIVE = Kind("a finite number >= 0", lambda v: is_number(v) and v >= 0)
STD = Kind("a standard deviation: a finite number >= 0", NON_NEGATIVE.test)
SEED = Kind("a seed: an integer >= 0", lambda v: is_integer(v) and v >= 0)
COUNT = Kind("a positive integer", lambda v: is_integer(v) and v >= 1)
PATH = Kind("a file name (a non-empty string)", lambda v: isinstance(v, str) and v != "")
TEXT = Kind("a string", lambda v: isinstance(v, str))



# --- messages --------------------------------------------------------------------

def as_toml(value):
    """value as written in TOML, on one line (floats exactly, nan and inf as TOML spells them).

    A value TOML has no spelling for (None, from a scenario dict) is shown by its repr.
    """
    if isinstance(value, (list, tuple)):
        return "[%s]" % ", ".join(as_toml(v) for v in value)
    if isinstance(value, dict):
        return "{%s}" % ", ".join("%s = %s" % (k if _BARE_KEY.match(str(k)) else as_toml(k), as_toml(v))
                                  for k, v in value.items())
    import tomli_w

    try:
        return tomli_w.dumps({"v": value})[len("v = "):].strip()
    except TypeError:
        return repr(value)


def refusal(section, key, value, predicate):
    """'[section] key = <value> <predicate>': the one line every malformed value gets.

    section None: a top-level key.
    """
    where = "" if section is None else "[%s] " % section
    return "%s%s = %s %s" % (where, key, as_toml(value), predicate)


def key_problem(section, key, value, kind, note=""):
    """The refusal of one value of a kind (Kind or Choice), or None; note is appended."""
    predicate = kind.problem(value)
    if predicate is None:
        return None
    return refusal(section, key, value, predicate + note)
