site_name: sensorplan
site_description: Multi-objective sensor planning for an eye-on-hand camera
docs_dir: docs
site_dir: build/site
theme:
  name: readthedocs
  # No web fonts or scripts fetched from elsewhere: the site is whole offline.
  include_homepage_in_sidebar: true
  highlightjs: false
nav:
  - Home: index.md
  - Design: design.md
  - Benchmarks: benchmarks.md
  - API reference: api.md
  - Changelog: changelog.md
markdown_extensions:
  - toc:
      permalink: true
  - tables
  - admonition
  - pymdownx.superfences
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
plugins:
  - search
  - include-markdown
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [python]
          # The stubs, not the compiled module: the same pages with or without a build.
          options:
            allow_inspection: false
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            show_signature_annotations: true
            separate_signature: true
            filters: public
            show_if_no_docstring: true
