"""Numeric evaluation backed by the generated C (placeholder: being written for issue 8)."""


def compile_eom(eom, **options):
    raise NotImplementedError("compiled evaluation is being written")
