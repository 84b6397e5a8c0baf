site_name: serialdyn
site_description: Equations of motion of serial manipulators, symbolic in CasADi, exported to C
repo_name: serialdyn
docs_dir: docs
theme:
  name: material
  font: false  # system fonts: the site needs no network
  features:
    - content.code.copy
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.superfences
hooks:
  - hooks/offline_mathjax.py  # copies MathJax into the site
extra_javascript:
  - javascripts/mathjax.js
  - mathjax/tex-mml-chtml.js
validation:
  nav:
    omitted_files: warn  # with --strict, a page left out of nav fails the build
# The pipeline's order: describe a robot, derive and check its equations, export C.
nav:
  - index.md
  - theory.md
  - descriptions.md
  - urdf.md
  - mjcf.md
  - checking.md
  - notation.md
  - customized.md
  - kinematics.md
  - derivatives.md
  - identification.md
  - c-code.md
  - compiled.md
  - performance.md
  - validation.md
