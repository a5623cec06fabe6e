# The wig-gym documentation site: `mkdocs build --strict` (or `bash .ci/steps/docs.sh`).
# Why MkDocs-Material + mkdocstrings: see docs/about-the-site.md.
site_name: wig-gym
site_description: >-
  Gymnasium environments for the longitudinal flight of a wing-in-ground-effect vehicle,
  classical controllers and Stable-Baselines3 policies.
repo_name: wig-gym
docs_dir: docs
site_dir: site
strict: true
use_directory_urls: true

# docs/_scripts holds the build's Python (hooks, generators, the griffe extension).
exclude_docs: |
  _scripts/

hooks:
  - docs/_scripts/hooks.py

validation:
  nav:
    omitted_files: warn
    not_found: warn
    absolute_links: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

theme:
  name: material
  # No web fonts: the site must render offline (CI has no network), with the system fonts.
  font: false
  features:
    - navigation.sections
    - navigation.top
    - navigation.indexes
    - content.code.copy
    - search.highlight
    - toc.follow
  palette:
    - scheme: default
      primary: indigo
      accent: deep orange

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.highlight:
      use_pygments: true
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

plugins:
  - search
  - autorefs
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: google
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false
            extensions:
              - docs/_scripts/griffe_rst.py:RSTRoles
            filters: public
            show_if_no_docstring: true
            show_root_heading: false
            show_root_toc_entry: false
            show_source: false
            show_submodules: false
            members_order: source
            heading_level: 2
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true
            signature_crossrefs: false
            show_symbol_type_heading: true
            show_symbol_type_toc: true
            summary: true

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Tutorials: tutorials.md
  - Environments:
      - Overview: envs.md
      - WIGHeight-v0: environments/WIGHeight-v0.md
      - WIGFlare-v0: environments/WIGFlare-v0.md
      - WIGThrustAltitude-v0: environments/WIGThrustAltitude-v0.md
      - Conditions (wind, sea, turbulence): conditions.md
      - Architecture: architecture.md
  - Physics and the paper:
      - Physics model: model.md
      - Sea surface: sea.md
      - Turbulence: turbulence.md
      - Wind: wind.md
      - Paper reproduction: paper.md
      - Identifying the default vehicle: identify.md
  - Controllers and agents:
      - Baselines: baselines.md
      - Training: training.md
      - Evaluation: evaluation.md
      - Sweeps: sweeps.md
  - Results:
      - Results at the default rungs: results.md
      - RL across training seeds: rl_benchmark.md
      - Rare contact probabilities: rare_events.md
  - Benchmarks: benchmarks.md
  - Glossary: glossary.md
  - About this site: about-the-site.md
  # "API reference" is appended by docs/_scripts/hooks.py: one page per public module.
