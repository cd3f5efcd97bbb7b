site_name: brakevib
site_description: Friction-induced vibration of disc brakes, as software
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  _hooks/

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The model and its errata: model.md
  - Tutorials:
      - Simulate a brake application: tutorials/simulate.md
      - Spectrum and phase plane: tutorials/spectrum-phase-plane.md
      - Stability of steady sliding: tutorials/stability.md
      - "A disc brake from finite elements: mode-coupling squeal": tutorials/fe-disc-brake.md
      - Bifurcation diagrams: tutorials/bifurcation.md
      - Lyapunov exponents: tutorials/lyapunov.md
      - Stick-slip and braking stops: tutorials/stickslip.md
      - Sweeps on a cluster: tutorials/cluster.md
      - "Basins of attraction: which disturbance makes a brake squeal": tutorials/basins.md
      - The interactive explorer: tutorials/explorer.md
      - Squeal propensity under scatter: tutorials/uq.md
  - In depth:
      - Systems, the one interface: systems.md
      - "Your own model: model files": model-files.md
      - Stability analysis: stability.md
      - "Squeal propensity under scatter: probability, sensitivity": uq.md
      - Nonlinear dynamics: dynamics.md
      - "Nonlinear dynamics: what the brake does": dynamics_findings.md
      - Stick-slip done right: stickslip.md
      - Periodic orbits and continuation: periodic.md
      - Basins of attraction and the critical disturbance: basins.md
  - Reference:
      - Command line: reference/cli.md
      - Python API: reference/api.md
  - Validation: validation.md
  - Performance: performance.md

theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
  palette:
    primary: indigo

hooks:
  - docs/_hooks/register_cli.py

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  - mkdocs-click

plugins:
  - search
  - markdown-exec
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            members_order: source
            heading_level: 3
            filters: ["!^_"]
            show_signature_annotations: true
            separate_signature: true

validation:
  omitted_files: info
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
