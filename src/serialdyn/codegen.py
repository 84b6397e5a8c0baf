"""C code generation (placeholder: being written for issue 4)."""


def generate_c(eom, directory, name, **options):
    raise NotImplementedError("C export is being written")
