# Why MkDocs + mkdocstrings: the guide's pages are already Markdown, so they go into the nav as they are.
site_name: rvq
site_description: Real-valued Q-learning for cooperative robots, and rvq's agents on any Gymnasium task.
docs_dir: docs
site_dir: build/site
strict: true
# the generators the build runs (the CLI's and every config key's pages); not pages themselves
hooks:
  - docs/hooks/generated.py
exclude_docs: |
  hooks/
  snippets/

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

theme:
  name: material
  font: false  # the theme's web fonts come from a CDN; the system fonts need no network
  features:
    - navigation.sections
    - content.code.copy

nav:
  - Home: index.md
  - Tutorial:
      - Getting started: getting-started.md
  - How-to:
      - Recipes: how-to.md
      - Any Gymnasium task: gym.md
      - Deep RL baselines: baselines.md
  - Reference:
      - Python API: reference/api.md
      - Configuration keys: reference/config.md
      - Command line: reference/cli.md
      - A run's folder: reference/run-folder.md
  - Explanation:
      - Architecture: architecture.md
      - Engines and throughput: performance.md
  - Results:
      - Reproducing the paper: reproduction.md

markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: [docs/snippets]
      check_paths: true  # an included file that is missing fails the build

plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: null  # rvq's docstrings are prose with ``code``, not Google or NumPy sections
            show_root_heading: true
            show_source: false
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
            heading_level: 2
