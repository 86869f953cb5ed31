# The documentation site: pip install -e '.[docs]', then `mkdocs serve` (live) or `mkdocs build --strict`.
# Reference tables, the results pages and the changelog are generated at build time by app/docsite/hook.py.
site_name: mandelbulb
site_description: A real-time Mandelbulb explorer and renderer on the GPU
docs_dir: docs
strict: true

theme:
  name: material
  font: false          # the system's fonts: the build and the site fetch nothing from elsewhere
  features:
    - navigation.sections
    - navigation.indexes
    - content.code.copy

hooks:
  - app/docsite/hook.py

markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
  - attr_list
  - pymdownx.superfences

validation:
  links:
    absolute_links: warn
    unrecognized_links: warn
    anchors: warn

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - User guide:
      - Stills and posters: guide/render.md
      - Flights and videos: guide/animate.md
      - The viewer: guide/viewer.md
      - Commands and flags: guide/commands.md
      - Parameters and scenes: guide/parameters.md
      - Scene and path files: guide/files.md
  - How it renders:
      - rendering/index.md
      - Riding and the riding factor: rendering/riding.md
      - The riding test: riding-test.md
      - The DE's far field: de-far-field.md
      - Deep zoom: rendering/deep-zoom.md
      - Mesh export: rendering/mesh.md
      - Light 1's shadow: rendering/shadows.md
      - Double precision: double-precision.md
      - Stills, antialiasing, the look: stills.md
      - AO, exhausted rays, refined hits: ao.md
      - Shadow bundles: shadow-bundles.md
      - Shader defines: shader-defines.md
      - What the GPU measurements explain: rendering/measurements.md
  - Benchmarks: benchmarks.md
  - Results: results/index.md
  - What we tried: what-we-tried.md
  - Contributing: contributing.md
  - Licence: licence.md
  - Changelog: changelog.md
