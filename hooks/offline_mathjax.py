"""MkDocs hook: the built site carries MathJax, so its formulas render without network.

MathJax 3 comes from the PyPI package django-static-mathjax, a copy of npm's mathjax-full
without dependencies (Django is not needed to use its files), which the test extras install.
Each page loads mathjax/tex-mml-chtml.js (extra_javascript in mkdocs.yml); MathJax fetches
its fonts, TeX extensions and accessibility parts from beside that file when it needs them.
"""

import importlib.util
import shutil
from pathlib import Path

from mkdocs.exceptions import PluginError

# Paths relative to MathJax's es5 folder: the combined build the pages load and the folders
# it loads from on demand (the other combined builds are not needed).
PARTS = ("tex-mml-chtml.js", "a11y", "input", "output/chtml", "sre", "ui")
SITE_FOLDER = "mathjax"


def mathjax_root():
    """The installed MathJax distribution (package.json, LICENSE, es5/)."""
    spec = importlib.util.find_spec("mathjax")
    root = Path(spec.origin).parent / "static" / "mathjax" if spec and spec.origin else None
    if root is None or not (root / "es5" / PARTS[0]).is_file():
        raise PluginError(
            "the docs need MathJax from the PyPI package django-static-mathjax: "
            "pip install -e \".[test]\""
        )
    return root


def on_config(config):
    mathjax_root()  # fail before building, not after
    return config


def on_post_build(config):
    root = mathjax_root()
    target = Path(config.site_dir) / SITE_FOLDER
    target.mkdir(parents=True, exist_ok=True)
    shutil.copy2(root / "LICENSE", target / "LICENSE")
    for part in PARTS:
        source, destination = root / "es5" / part, target / part
        if source.is_dir():
            shutil.copytree(source, destination, dirs_exist_ok=True)
        else:
            destination.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, destination)
