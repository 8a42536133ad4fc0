# The documentation site: `pip install -e ".[docs]" && mkdocs build --strict` (CI runs it).
# MkDocs Material + mkdocstrings: the model document, the guides and the reports are Markdown
# already (rendered as they are on the repository page), and mkdocstrings reads the numpydoc
# docstrings statically with griffe, so the API pages need no import and no extra markup.
site_name: aofstsm
site_description: Numba-accelerated batch experiments for fractional-order super-twisting SMC of robot manipulators
docs_dir: docs
site_dir: site
strict: true
# Page links go to files (guide/tuning.html), so the built site reads from disk, offline.
use_directory_urls: false
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
hooks:
  - docs/hooks.py
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_signature_annotations: true
            separate_signature: true
            heading_level: 3
            members_order: source
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - Quick start (README): readme.md
  - Model (equations): model.md
  - User guide:
      - Install: guide/install.md
      - Command line and config groups: guide/cli.md
      - Sweeps and the results dataset: guide/sweeps.md
      - Reading results (pandas, DuckDB, polars): guide/results.md
      - Figures: guide/figures.md
      - More than one machine (Ray): guide/ray.md
      - Tuning: guide/tuning.md
      - Comparing controllers: guide/compare.md
      - Robustness, stability maps, PUMA 560: guide/robustness.md
  - API reference: api.md
  - Reports:
      - Reproduction of the paper: reproduction.md
      - Tuned gains against printed gains: tuned.md
      - Benchmarks: benchmarks.md
      - Launcher benchmark: benchmarks-launcher.md
      - n-joint benchmark: benchmarks-ndof.md
      - Changelog: changelog.md
exclude_docs: |
  hooks.py
