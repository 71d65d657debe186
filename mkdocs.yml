# The documentation site (`make docs`: HTML in build/site, warnings are errors). The pages
# from the README, BENCHMARKS.md, examples/, the TOML key reference and the API reference are
# generated at build time by tools/docs_hooks.py; docs/ holds the guide and the errata.
# Why mkdocs-material + mkdocstrings rather than Sphinx (measured on this 2-core machine under
# the same load): the whole site builds in 10.4 s wall (4.0 s CPU) and clean, while Sphinx
# autodoc of the API alone took 47.7 s (19.2 s CPU: it imports every module, numba, MuJoCo,
# Pinocchio, CasADi) with 30 docutils warnings and errors on the docstrings, which are written
# for Markdown (``code``, bullet lists), and would need myst-parser for the Markdown guide.
site_name: reorient
site_description: Inertial reorientation of robots, from closed forms to full physics
docs_dir: docs
site_dir: build/site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
hooks:
  - tools/docs_hooks.py
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_submodules: false
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
validation:
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
nav:
  - Home: index.md
  - User guide: guide.md
  - Examples: examples.md
  - TOML keys: keys.md
  - Example robots: example-robots.md
  - Errata: errata.md
  - Benchmarks: benchmarks.md
