site_name: serialdyn
site_description: Equations of motion of serial manipulators, symbolic in CasADi, exported to C
repo_name: serialdyn
docs_dir: docs
theme:
  name: material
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
extra_javascript:
  - javascripts/mathjax.js
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js
