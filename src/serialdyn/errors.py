"""The one exception users catch, and the one warning they may choose to make an error."""

import numbers


class SerialdynError(ValueError):
    """Bad input: the message names the field, the value and what was expected."""


class PhysicalConsistencyWarning(UserWarning):
    """Published data that no rigid body can have, loaded as published.

    A positive semidefinite inertia whose principal moments break the triangle inequality
    (the largest exceeds the sum of the other two) gives a positive semidefinite inertia
    dyad M_i, so the equations of motion stay well defined, but no distribution of
    non-negative mass has it: such sets usually lump a motor rotor into a link, leave moments
    that do not enter the dynamics at zero, or were rounded. ``strict=True`` on a description
    makes this an error.
    """


def describe(value, limit=60):
    """A short repr of a user's value for an error message (a numpy scalar as the number it
    holds, not np.float64(...)), on one line: an array's repr breaks its rows over lines."""
    if type(value).__module__ == "numpy" and getattr(value, "shape", None) == ():
        value = value.item()
    try:
        text = repr(value)
    except ValueError:  # an integer beyond Python's limit for converting integers to text
        text = f"<an integer of {value.bit_length()} bits>"
    if "\n" in text:   # what is shown, joined in time linear in it
        text = " ".join(line.strip() for line in text[:2 * limit].splitlines())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def checked_count(value, field, low, high=None):
    """``value`` if it is an integer >= ``low`` (and <= ``high``), else an error naming ``field``."""
    if (isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < low
            or (high is not None and value > high)):
        bound = f">= {low}" if high is None else f"from {low} to {high}"
        raise SerialdynError(f"{field}: {describe(value)} is not a count; expected an integer {bound}")
    return int(value)


def checked_flag(value, field, none=False):
    """``value`` as a bool if it is True or False (numpy's too), or None where ``none`` allows
    it (a choice left to a default), else an error naming ``field``: a string such as "no"
    would otherwise be read by its truthiness."""
    if none and value is None:
        return None
    if not (isinstance(value, bool) or (type(value).__module__ == "numpy" and type(value).__name__.startswith("bool"))):
        expected = "True, False or None" if none else "True or False"
        raise SerialdynError(f"{field}: {describe(value)} is not a flag; expected {expected}")
    return bool(value)


def reason(error):
    """Why a file operation failed, for a message: an OSError's strerror, or the message of
    the ValueError with which open() and mkdir() refuse a path holding a NUL."""
    return getattr(error, "strerror", None) or str(error)
