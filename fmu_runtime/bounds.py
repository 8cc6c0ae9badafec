"""The declared bounds of a parameter and their one check: what the base refuses before any rule.

A parameter's minimum is written into the model description as FMI's `min`, which is
inclusive; several of the models' bounds are strict (a time constant lam > 0 is declared with
minimum 0). So how a bound is checked is a `Bound` beside the declaration, which the model
description never sees: whether the minimum is excluded, an upper bound, the message of a
value out of bounds, and the String choice under which the bound holds at all (a circle's
radius only while shape = circle). The base (fmu_base.FmuSlave.validate) checks every declared
parameter with `refusal`, in declaration order, before the rules a model adds that tie several
parameters together.
"""

from typing import NamedTuple

__all__ = ["Bound", "refusal"]


class Bound(NamedTuple):
    """How a parameter's declared bounds are checked (nothing of it is in the model description)."""

    strict: bool = False        # the minimum is excluded: value > minimum
    maximum: float = None       # an upper bound, or None
    strict_max: bool = False    # the maximum is excluded: value < maximum
    message: str = None         # "%s = %r ..." of (name, value): the refusal; None: said from the bounds
    when: tuple = None          # (String parameter, its values): the bound holds only while it has one


FREE = Bound()


def refusal(name, value, minimum=None, bound=FREE, choices=None):
    """Why `value` of the parameter `name` is out of its declared bounds, or None.

    A Real must be finite; a String, one of its choices (None: any).
    """
    if choices is not None:
        return None if value in choices else "%s = %r must be one of %s" % (name, value, ", ".join(choices))
    if isinstance(value, str):
        return None
    if value - value != 0:      # NaN or +-inf (an int is always finite)
        return "%s = %r is not finite" % (name, value)
    low = minimum is None or (value > minimum if bound.strict else value >= minimum)
    high = bound.maximum is None or (value < bound.maximum if bound.strict_max else value <= bound.maximum)
    if low and high:
        return None
    return (bound.message or _said(minimum, bound)) % (name, value)


def _said(minimum, bound):
    """The default message of a value out of bounds, a template of (name, value)."""
    if bound.maximum is None and minimum == 0:
        return "%s = %r must be positive" if bound.strict else "%s = %r must not be negative"
    parts = []
    if minimum is not None:
        parts.append("%s %r" % (">" if bound.strict else ">=", minimum))
    if bound.maximum is not None:
        parts.append("%s %r" % ("<" if bound.strict_max else "<=", bound.maximum))
    return "%s = %r must be " + " and ".join(p.replace("%", "%%") for p in parts)
