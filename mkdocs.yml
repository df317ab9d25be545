site_name: dynscale
site_description: Dynamic time scaling of robot trajectories, for rigid and elastic-joint robots
repo_name: dynscale
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  make_figures.py
  hooks.py
hooks:
  - docs/hooks.py

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.suggest

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

extra_javascript:
  - javascripts/katex-render.js
  - https://unpkg.com/katex@0.16.11/dist/katex.min.js
  - https://unpkg.com/katex@0.16.11/dist/contrib/auto-render.min.js
extra_css:
  - https://unpkg.com/katex@0.16.11/dist/katex.min.css

plugins:
  - search
  - mkdocs-jupyter:
      include: ["notebooks/*.ipynb"]
      execute: !ENV [DOCS_EXECUTE, true]
      allow_errors: false
      include_source: true
      cache: false
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
            show_if_no_docstring: false
            heading_level: 2

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Job files: job-files.md
  - Command line: cli.md
  - Sweeps: sweeps.md
  - Theory: theory.md
  - Tutorials:
      - notebooks/paper.ipynb
      - notebooks/scale.ipynb
      - notebooks/verify.ipynb
      - notebooks/optimize.ipynb
  - API reference:
      - api/index.md
      - Robots and trajectories: api/models.md
      - Limits: api/limits.md
      - Scaling and results: api/scaling.md
      - Simulation and verification: api/verify.md
      - Non-uniform timing: api/timing.md
      - Jobs and sweep files: api/jobs.md
      - Errors: api/errors.md
