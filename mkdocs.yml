site_name: exoopt
site_description: Optimal design of wearable shoulder robots — 3R spherical exoskeletons and cable-driven rehabilitators
# The address the site is served from (the sitemap and 404.html use it); `mkdocs serve`'s by default.
site_url: !ENV [EXOOPT_SITE_URL, "http://127.0.0.1:8000/"]
docs_dir: docs
strict: true
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
  nav:
    omitted_files: warn
    not_found: warn
    absolute_links: warn
hooks:
  - scripts/mkdocs_hooks.py
extra_javascript:
  - javascripts/mathjax-config.js
  - javascripts/mathjax/tex-svg-full.js
exclude_docs: |
  reproduction-notes.md

theme:
  name: material
  font: false          # the reader's system fonts: nothing loaded from another host
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
  palette:
    - scheme: default
      primary: teal

markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - attr_list
  - md_in_html
  - pymdownx.superfences   # no mermaid fences: Material would load mermaid.js from a CDN
  - pymdownx.highlight
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.snippets:
      base_path: [.]
      check_paths: true

plugins:
  - search
  - glightbox:
      zoomable: true
      skip_classes: [no-lightbox]
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false
            docstring_section_style: table
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            show_root_toc_entry: true
            show_symbol_type_heading: true
            show_symbol_type_toc: true
            heading_level: 3
            members_order: source
            show_submodules: false
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true
            signature_crossrefs: true
            filters: ["!^_"]

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - 'Tutorial: one patient': tutorials/one-patient.md
  - Concepts:
      - Frames and conventions: conventions.md
      - The human model: human-model.md
      - The 3R exoskeleton: exoskeleton-model.md
      - The cable rehabilitator: cable-model.md
      - Cable configurations: cable-configurations.md
      - Cable stiffness: cable-stiffness.md
      - Constraints and margins: constraints.md
      - Interval enclosures: intervals.md
      - Certified range of motion: certify.md
      - The optimisers: optimisation.md
  - How-tos:
      - Evaluate my design: howto/evaluate-design.md
      - Optimise for my task from recorded orientations: howto/recorded-task.md
      - Add a constraint: howto/add-constraint.md
      - Minimal tensions for my load: howto/minimal-tensions.md
      - Design a rehabilitator for an exercise: howto/exercise-rehabilitator.md
      - Design for 90 % of a clinic's patients: howto/population.md
      - Hold a clinic's patients' arms: howto/population-cable.md
      - Run on a cluster: cluster.md
  - Python API: python-api.md
  - Command line: cli.md
  - Pictures: gallery.md
  - Examples: examples.md
  - Reproduction of the papers: reproduction.md
  - API reference:
      - exoopt.exo: api/exo.md
      - exoopt.human: api/human.md
      - exoopt.cable: api/cable.md
      - exoopt.constraints, exoopt.intervals: api/constraints.md
      - exoopt.optimize: api/optimize.md
      - exoopt.sampling: api/sampling.md
      - Pictures (exoopt.plotting, exoopt.render): api/pictures.md
  - Design of the code:
      - Architecture: architecture.md
      - Dependencies: dependencies.md
      - Testing: testing.md
  - About:
      - References and citing: references.md
      - Changelog: changelog.md
      - Licence: licence.md
