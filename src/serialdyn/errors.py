"""The one exception users catch: every problem with what they passed in."""


class SerialdynError(ValueError):
    """Bad input: the message names the field, the value and what was expected."""


def describe(value, limit=60):
    """A short repr of a user's value for an error message."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
