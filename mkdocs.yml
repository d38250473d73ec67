# The documentation site: `make docs` builds it into site/ (`make docs MKDOCS_FLAGS=--strict`,
# as CI runs it, turns every warning into an error: a broken link, an anchor that does not
# exist, a page left out of the navigation, a docstring mkdocstrings cannot read).
site_name: dffsm
site_description: >-
  Dual-arm free-floating space manipulators: models, simulation and control (SMDO + ADSC)
  on Pinocchio
docs_dir: docs
site_dir: site

# docs/gen_api.py writes the API reference and the option reference at build time (a script
# for mkdocs-gen-files); docs/griffe_roles.py is a Griffe extension. Neither is a file of the site.
exclude_docs: |
  gen_api.py
  griffe_roles.py

theme:
  name: material
  features:
    - navigation.sections
    - navigation.indexes
    - navigation.top
    - navigation.footer
    - toc.follow
    - search.highlight
    - content.code.copy
  palette:
    - media: "(prefers-color-scheme: light)"
      scheme: default
      toggle:
        icon: material/weather-night
        name: Dark mode
    - media: "(prefers-color-scheme: dark)"
      scheme: slate
      toggle:
        icon: material/weather-sunny
        name: Light mode

# A broken link or anchor, or a page that no navigation entry reaches, is a warning, which
# --strict makes an error.
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

nav:
  - Home: index.md
  - User guide:
      - Getting started: getting-started.md
      - Running scenarios and reading results: running.md
      - Robots: robots.md
      - Controllers, observers and adaptive laws: control.md
      - Nonzero momentum: momentum.md
      - Pose tracking: pose.md
      - Capturing a spinning target: capture.md
      - "After the capture: detumbling": detumble.md
      - "Studies: sweeps, tuning, benchmark": studies.md
      - Figures and 3-D playback: figures.md
      - The command line: cli.md
      - Every option: cli-options.md
  - Reference:
      - Scenario and sweep keys: scenario-keys.md
      - Mathematics: math.md
      - Architecture: architecture.md
      - Adding a member of a family: extending.md
      - Notebooks: notebooks.md
      - Performance: performance.md
  # one page per public module, found in the package tree at build time (docs/gen_api.py)
  - API reference: reference/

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
  - pymdownx.superfences
  # docs/math.md writes TeX between $...$ and $$...$$; MathJax typesets it in the browser
  - pymdownx.arithmatex:
      generic: true

extra_javascript:
  - assets/mathjax.js
  # MathJax is fetched by the reader's browser when a page is opened, not by the build
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js

plugins:
  - search
  - gen-files:
      scripts:
        - docs/gen_api.py
  - literate-nav:
      nav_file: SUMMARY.md
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            # the docstrings write cross-references as Sphinx roles (:func:`name`): links here
            extensions:
              - docs/griffe_roles.py:SphinxRoles
            docstring_style: google
            docstring_section_style: list
            # a name without a docstring is not part of the documented interface
            show_if_no_docstring: false
            filters: ["!^_"]
            members_order: source
            merge_init_into_class: true
            # a page per module: the module's name is the page's heading, its members below
            show_root_heading: true
            show_root_full_path: true
            heading_level: 1
            show_submodules: false
            show_source: false
            show_signature_annotations: true
            separate_signature: true
            show_symbol_type_heading: true
            show_symbol_type_toc: true
