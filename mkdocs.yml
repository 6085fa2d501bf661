# The guide as a static site: pip install '.[docs]', then `mkdocs build` (or `mkdocs serve`).
# tests/test_docs.py builds it with --strict.
site_name: Trailblaze
site_description: Validate exploration policies on a simulated quadruped before hardware
docs_dir: docs
theme:
  name: material
  features: [navigation.sections, navigation.top, content.code.copy]
markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
  - pymdownx.superfences
nav:
  - Home: index.md
  - Use it:
      - Getting started: GETTING_STARTED.md
      - Scenarios: SCENARIOS.md
      - Writing a policy plugin: PLUGINS.md
      - Validating a policy: VALIDATE.md
      - Inspecting recordings: INSPECT.md
      - Training: TRAINING.md
  - Reference:
      - Explorer reference: EXPLORER.md
      - "Hardware realism": REALISM.md
      - "Sensors as they are": SENSORS.md
      - "Margins to failure": MARGINS.md
      - "Locomotion stacks": LOCOMOTION.md
      - "Any quadruped model": ROBOTS.md
      - "Worlds: maps, buildings, people": WORLDS.md
      - Deploying a validated policy: DEPLOY.md
      - ONNX export: ONNX.md
      - Exploration near its limit: EXPLORATION.md
      - A learned explorer against the tour: LEARNED-EXPLORER.md
      - Design: DESIGN.md
      - Reliability: RELIABILITY.md
  - Figures:
      - Results: RESULTS.md
      - "Worlds: results": WORLDS-RESULTS.md
      - "Figures re-measured": REMEASURED.md
      - Benchmarks: BENCHMARKS.md
      - Changelog of the figures: CHANGELOG.md
