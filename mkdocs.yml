site_name: mpsflood
site_description: MPS simulator of drift-timber floods at bridges (Gotoh, Sakai & Hayashi 2002)
docs_dir: docs
site_dir: site
theme:
  name: readthedocs
markdown_extensions:
  - toc:
      permalink: true
  - tables
nav:
  - Home: index.md
  - Usage: usage.md
  - From a question to an answer: question.md
  - Scenes: scenes.md
  - Ensembles: ensembles.md
  - Three dimensions: three_d.md
  - The model: model.md
  - The code: code.md
  - Validation: validation.md
  - Performance: performance.md
  - Config reference: reference/config.md
  - Notes:
      - Performance history: notes/history.md
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
not_in_nav: |
  /results/
