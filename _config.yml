# Jupyter Book (version 1) configuration. Build with:
#   python tools/build_book.py   (the notebooks in parallel, then the next line)
#   jupyter-book build . -W -n --keep-going
title: Delta Robot MPC
author: The Delta Robot MPC authors
copyright: "2026"
logo: ""
only_build_toc_files: true
exclude_patterns: [_build, .venv, "**.ipynb_checkpoints", .pytest_cache, .hypothesis, tests, benchmarks, deltalib, .ci, README.md, CONTRIBUTING.md]

execute:
  # Every build executes the notebooks; results are cached by content in _build.
  execute_notebooks: cache
  timeout: 120
  allow_errors: false
  # Anything a notebook writes to stderr (warnings included) fails the build.
  stderr_output: error

parse:
  # Listing any extension replaces jupyter-book's defaults, so all are listed.
  myst_enable_extensions:
    - amsmath
    - colon_fence
    - deflist
    - dollarmath
    - html_admonition
    - html_image
    - smartquotes
    - substitution

bibtex_bibfiles:
  - book/references.bib

latex:
  latex_documents:
    targetname: book.tex

html:
  use_issues_button: false
  use_repository_button: false
  use_edit_page_button: false
  use_download_button: true
  use_multitoc_numbering: true
  extra_footer: ""
  home_page_in_navbar: true
  comments:
    hypothesis: false
    utterances: false

# No Binder, Colab, JupyterHub or Thebe: the book is read offline.
launch_buttons:
  notebook_interface: classic
  binderhub_url: ""
  jupyterhub_url: ""
  colab_url: ""
  thebe: false

sphinx:
  local_extensions:
    bookfixes: book/_ext
  extra_extensions:
    - sphinx_exercise
    - sphinx-mathjax-offline
    - sphinx.ext.autodoc
    - sphinx.ext.napoleon
  config:
    numfig: true
    math_numfig: true
    math_eqref_format: "({number})"
    bibtex_reference_style: author_year
    bibtex_default_style: plain
    html_show_copyright: true
    nb_merge_streams: true
    # Widgets are live only in Jupyter; the HTML shows static fallback figures, so it
    # loads no widget JavaScript (which would come from a CDN).
    nb_ipywidgets_js: {}
    nb_execution_show_tb: true
    napoleon_google_docstring: false
    napoleon_numpy_docstring: true
    # one list of parameters: napoleon's fields, which autodoc completes with the
    # type hints of the documented ones (instead of a second list of its own)
    napoleon_use_param: true
    napoleon_use_rtype: true
    napoleon_use_ivar: true
    autodoc_member_order: bysource
    autodoc_typehints: description
    autodoc_typehints_description_target: documented_params
    # The book is built offline (no intersphinx), so references to classes outside
    # deltalib (numpy, python-control, ...) cannot resolve; deltalib's own still must.
    nitpick_ignore_regex:
      - ["py:(class|obj|exc|func|meth|attr|data|mod)", "^(?!deltalib\\.).*"]
    html_favicon: book/_static/favicon.svg
    html_context:
      default_mode: light
    html_theme_options:
      use_download_button: true
      navigation_with_keys: false
      # pydata-sphinx-theme 0.17 puts a search field in a top navbar unless this is
      # set here (it ignores sphinx-book-theme's theme.conf): that navbar is a second
      # search box and holds a hidden first ".primary-toggle", so the themes' scripts
      # bound the hidden button and the visible one did nothing on a phone.
      navbar_persistent: []
      search_bar_text: "Search the book..."
