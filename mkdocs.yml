site_name: jsb-npc
site_description: Nonlinear predictive flight control (Eq. 12 of the NPC paper) flown against the paper model and JSBSim
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
hooks:
  - scripts/docs_hooks.py
nav:
  - Home: index.md
  - Theory: theory.md
  - Paper errata: paper-errata.md
  - Cases: cases.md
  - Aircraft data: aircraft-data.md
  - Plants: plants.md
  - Scenarios: scenarios.md
  - Studies: studies.md
  - Stability margins: margins.md
  - Identify: identify.md
  - Outputs: outputs.md
  - Performance: performance.md
  - Development: development.md
  - Changelog: changelog.md
