site_name: quadbench
site_description: Quadrotor simulation and a fair, reproducible comparison of tracking controllers
repo_name: quadbench
strict: true
nav:
  - Home: index.md
  - User guide: guide.md
  - Experiment files: files.md
  - Model: model.md
  - Write your own controller: plugins.md
  - Architecture: architecture.md
  - Sweep datasets: dataset.md
  - Safety: safety.md
  - API reference: api.md
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            members_order: source
            filters: ["!^_"]
markdown_extensions:
  - toc:
      permalink: true
  - admonition
