"""LaTeX in textbook notation (placeholder: being written for issue 6)."""


def latex(eom, name):
    raise NotImplementedError("LaTeX printing is being written")
