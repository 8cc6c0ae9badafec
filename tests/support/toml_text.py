"""A value as the harness's error messages spell it: TOML on one line."""

import tomli_w


def toml_text(value):
    """value as TOML on one line (the message's spelling of it)."""
    if isinstance(value, list):
        return "[%s]" % ", ".join(toml_text(v) for v in value)
    if isinstance(value, dict):
        return "{%s}" % ", ".join("%s = %s" % (k, toml_text(v)) for k, v in value.items())
    return tomli_w.dumps({"v": value})[4:].strip()
