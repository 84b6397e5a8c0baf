"""The layout's rule, read from the imports: a stage imports only the stages below it.

    {errors, progress} < geometry < descriptions < mechanics < {c, notation} < evaluation < the surface
    (serialdyn/__init__, equations, cli, __main__)

c and notation stand side by side and do not import each other. Function-level imports
count: deferring an import does not make it allowed.
"""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "serialdyn"
RANK = {"errors": 0, "progress": 0, "geometry": 1, "descriptions": 2, "mechanics": 3, "c": 4, "notation": 4,
        "evaluation": 5, "identification": 6, "__init__": 7, "equations": 7, "cli": 7, "__main__": 7}


def module_of(path):
    return path.relative_to(PACKAGE).with_suffix("").parts


def stage(parts):
    """The stage of a module of serialdyn given by its dotted parts below the package."""
    return parts[0] if parts else "__init__"


def imported_modules(path):
    """(line, dotted parts below serialdyn) of every serialdyn module or package that
    ``path`` imports, at any depth of the code."""
    parts = module_of(path)
    package = parts[:-1]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level:
            base = package[: len(package) - node.level + 1]
            target = (*base, *node.module.split(".")) if node.module else base
            if node.module is None:  # from . import a, b: a and b are modules
                for alias in node.names:
                    yield node.lineno, (*target, alias.name)
            else:
                yield node.lineno, target
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module]
            for name in names:
                if name == "serialdyn" or name.startswith("serialdyn."):
                    yield node.lineno, tuple(name.split(".")[1:])


def imported_stages(path):
    return ((line, stage(target)) for line, target in imported_modules(path))


MODULES = sorted(PACKAGE.rglob("*.py"))


@pytest.mark.parametrize("path", MODULES, ids=[str(p.relative_to(PACKAGE)) for p in MODULES])
def test_a_stage_imports_only_the_stages_below_it(path):
    own = stage(module_of(path))
    assert own in RANK, f"{path}: stage {own!r} is not in the layout; add it to RANK and to docs/index.md"
    for line, other in imported_stages(path):
        if other == own or other not in RANK or RANK[own] == 7:
            continue
        assert RANK[other] < RANK[own], f"{path.name}:{line} ({own}) imports {other}, which is not below it"


def test_every_stage_says_what_it_may_import():
    for package in sorted(p for p in PACKAGE.iterdir() if (p / "__init__.py").exists()):
        doc = ast.get_docstring(ast.parse((package / "__init__.py").read_text()))
        assert doc and "May import:" in doc, f"{package.name}/__init__.py lacks its rule"


def test_no_import_circle():
    graph = {}
    for path in MODULES:
        here = module_of(path)
        here = here[:-1] if here[-1] == "__init__" else here
        graph[here] = {t for _, t in imported_modules(path) if t != here and t != ()}
    done, active = set(), []

    def visit(node):
        if node in active:
            raise AssertionError("import circle: " + " -> ".join(".".join(m) for m in active[active.index(node):] + [node]))
        if node in done or node not in graph:
            return
        active.append(node)
        for other in graph[node]:
            visit(other)
        active.pop()
        done.add(node)

    for node in graph:
        visit(node)
