site_name: stewart_opt
site_description: Optimal kinematic design of Gough-Stewart platforms with the dimensionless three-point Jacobian
docs_dir: docs
strict: true
theme:
  name: material
  features: [navigation.sections, content.code.copy]
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            show_source: false
            show_root_heading: true
            heading_level: 2
            docstring_style: google
markdown_extensions:
  - tables
  - admonition
  - toc: {permalink: true}
  - pymdownx.superfences
nav:
  - Home: index.md
  - Tasks:
      - Neutral-pose design: neutral-design.md
      - Workspace design: workspace-design.md
      - Designs to a data sheet: datasheet-design.md
      - Sweeps and clusters: sweeps-and-clusters.md
      - Views, tables and MuJoCo models: exports.md
  - Reference:
      - Configuration: configuration.md
      - Commands and exit status: cli.md
      - Python API: api.md
      - Conventions: conventions.md
      - Formulation: formulation.md
      - Architecture: architecture.md
  - Findings:
      - The paper's claims, checked: reproduction.md
      - The data sheet's limits, tightened: datasheet.md
      - A design's own data sheet (H-840-like, mm): datasheet_h840.md
      - Performance: performance.md
