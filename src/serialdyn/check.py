"""Checking people's formulas against the derivation (placeholder: being written for issue 6)."""


class CheckReport:
    pass


def check(eom, formulas):
    raise NotImplementedError("the formula checker is being written")
