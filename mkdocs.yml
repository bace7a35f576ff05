site_name: sail_sb3
site_description: Learning from observation (SAIL, BCO, IUPE) for Gymnasium and Stable-Baselines3
repo_name: sail_sb3
docs_dir: docs
site_dir: site
strict: true
hooks:
  - docs/hooks.py
use_directory_urls: true
exclude_docs: |
  examples/
  hooks.py

theme:
  name: material
  # Offline: no Google Fonts request at build or view time (system fonts are used).
  font: false
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.suggest
  palette:
    - scheme: default
      primary: indigo
      accent: indigo

plugins:
  - search
  - autorefs
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          inventories: []
          options:
            docstring_style: google
            docstring_section_style: table
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            show_root_toc_entry: true
            show_signature: true
            show_signature_annotations: true
            separate_signature: true
            signature_crossrefs: false
            merge_init_into_class: true
            members_order: source
            filters: ["!^_"]
            show_if_no_docstring: false
            heading_level: 2

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.highlight:
      anchor_linenums: true
  - pymdownx.inlinehilite
  # ":x:" / ":white_check_mark:" become inline SVG icons (the theme bundles them; font: false
  # leaves no emoji font to draw the Unicode characters with)
  - pymdownx.emoji:
      emoji_index: !!python/name:material.extensions.emoji.twemoji
      emoji_generator: !!python/name:material.extensions.emoji.to_svg
  - pymdownx.superfences
  - pymdownx.tabbed:
      alternate_style: true
  - pymdownx.snippets:
      # Paths are relative to the repository root: docs/examples/*.py and the benchmark
      # tables under benchmarks/ are included verbatim, never copied by hand.
      base_path: ["."]
      check_paths: true

nav:
  - Home: index.md
  - Installation: installation.md
  - Quick start: quickstart.md
  - User guide:
      - Demonstrations: guide/demonstrations.md
      - Training and callbacks: guide/training.md
      - Logging and tensorboard: guide/logging.md
      - Saving, loading, resuming: guide/saving.md
      - Evaluation and P: guide/evaluation.md
      - Swapping SAIL in for BC or GAIL: guide/imitation.md
      - Continuous actions: guide/continuous.md
      - Learning from video: guide/video.md
      - Running benchmarks at scale: guide/scale.md
      - Hyper-parameter search: guide/tuning.md
  - Algorithms:
      - SAIL: algorithms/sail.md
      - BCO: algorithms/bco.md
      - IUPE: algorithms/iupe.md
      - GAIfO: algorithms/gaifo.md
  - Benchmarks: benchmarks.md
  - API reference:
      - SAIL: api/sail.md
      - BCO: api/bco.md
      - IUPE: api/iupe.md
      - GAIfO: api/gaifo.md
      - LfOAlgorithm: api/lfo.md
      - LfOPolicy: api/policies.md
      - Action heads: api/actions.md
      - Image environments: api/envs.md
      - Networks: api/networks.md
      - Buffers: api/buffers.md
      - Demonstrations: api/demos.md
      - Teachers: api/teachers.md
      - Evaluation: api/evaluation.md
      - Compatibility: api/compat.md
      - Command line: api/cli.md
      - Hyper-parameter files: api/hyperparams.md
  - Safe loading: safe-loading.md
  - Changelog: changelog.md
  - Contributing: contributing.md
