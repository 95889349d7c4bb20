site_name: reachavoid
site_description: Symbolic motion planning for the reach-avoid game
docs_dir: docs
site_dir: build/site
use_directory_urls: false
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - tables
  - attr_list
  - admonition
  - toc:
      permalink: true
  - pymdownx.superfences
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Writing scenarios: scenarios.md
  - The grid game: grid-game.md
  - Your own GR(1) formulas: gr1.md
  - The robots' game: robots.md
  - Teams: teams.md
  - Sweeps: sweeps.md
  - Driving robots: driving.md
  - The viewer: viewer.md

  - Exchange with other tools: exchange.md
  - Checks and theorems:
      - Checks: checks.md
      - The game, precisely: SEMANTICS.md
  - Architecture: ARCHITECTURE.md
  - Resources: RESOURCES.md
  - Performance: performance.md
  - The last bench run: bench-last.md
  - API reference: api.md
