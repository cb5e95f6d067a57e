# The documentation site: `pip install ".[docs]" && mkdocs build --strict` (into site/).
# The reference pages under docs/reference/ are written by `physswarm docs reference`; the
# results pages by `physswarm docs battery|twin|robustness|performance` (see each page's foot).
site_name: physswarm
site_description: Ishida's neighbour-only Turing-pattern swarm controller on a hex lattice and on Pymunk disk modules
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  # the system's fonts: a page loads nothing from another site (and opens offline)
  font: false
  features:
    - navigation.sections
    - navigation.indexes
    - navigation.top
    - content.code.copy
  palette:
    primary: indigo
extra_css:
  - stylesheets/extra.css
markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
  - attr_list
  - pymdownx.superfences
validation:
  omitted_files: warn
  not_found: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - Gallery: gallery.md
  - Tutorials:
      - First run: tutorials/first-run.md
      - A sweep: tutorials/sweep.md
      - Validating the paper: tutorials/validate.md
      - Your own controller and its regression test: tutorials/controller.md
  - How-to guides:
      - Dask and SLURM: how-to/cluster.md
      - Videos, snapshots, panels and plots: how-to/media.md
      - Robustness curves: how-to/robustness.md
      - The published program, headless: how-to/program.md
      - Comparing controllers: how-to/compare.md
      - Stopping, resuming, locks: how-to/stopping.md
  - Reference:
      - reference/index.md
      - World keys: reference/world-keys.md
      - World files: reference/world-files.md
      - Command line: reference/cli.md
      - File formats: reference/file-formats.md
      - Run store layout: reference/store.md
      - Outputs: reference/outputs.md
      - Exit statuses: reference/exit-statuses.md
      - The controller protocol: reference/controller.md
  - Explanation:
      - Architecture: explanation/architecture.md
      - The discrete model: explanation/discrete-model.md
      - How the lattice runs its moves: explanation/lattice-moves.md
      - The continuous substrate: explanation/continuous-substrate.md
      - Stability limits and invariants: explanation/stability.md
      - Which physics settings the results need: explanation/physics-settings.md
      - The published program and its twin: explanation/program-twin.md
      - The hardware model: explanation/hardware.md
      - The tolerant controller: explanation/tolerant-controller.md
      - The run store's keys: explanation/run-store.md
      - Regression verdicts: explanation/regression.md
  - Results:
      - results/index.md
      - Validation battery: results/battery.md
      - "Validation battery: tolerant": results/battery-tolerant.md
      - Twin and ablation: results/twin.md
      - Robustness curves: results/robustness.md
      - "Robustness: tolerant against turing": results/robustness-controllers.md
      - Performance: results/performance.md
