site_name: robocue
site_description: A motion pipeline for flight simulators whose motion platform is an industrial robot on a linear track
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - search.highlight
    - content.code.copy
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: null
            show_source: false
            show_root_heading: true
            members_order: source
            filters: ["!^_"]
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Guides:
      - Scenarios: guides/scenarios.md
      - Motion cueing: guides/motion-cueing.md
      - Tuning: guides/tuning.md
      - Batch evaluation: guides/batch-evaluation.md
      - The robot cell: guides/robot-cell.md
      - The robot link: guides/robot-link.md
      - Who may move the robot: guides/link-security.md
      - The whole chain: guides/whole-chain.md
      - Reading the report: guides/reading-the-report.md
      - Live flights: guides/live-flights.md
      - The 3-D view: guides/view.md
      - Out-the-window visuals: guides/flightgear.md
      - Several hosts: guides/several-hosts.md
      - Hardware in the loop: guides/hardware-in-the-loop.md
  - Reference:
      - Commands: reference/commands.md
      - Recordings and the CSV layout: reference/recordings.md
      - Supported aircraft: reference/aircraft.md
      - The robot cell's data: reference/robot-data.md
      - EGM: reference/egm.md
      - File formats: reference/files.md
      - The run database: reference/database.md
      - Exit statuses: reference/exit-codes.md
      - The link's keys and messages: reference/link.md
      - API: reference/api.md
  - Explanation:
      - Architecture: explanation/architecture.md
      - The cueing models: explanation/cueing-models.md
      - Motion fidelity: explanation/fidelity.md
      - The joint-space MPC: explanation/mpc.md
      - Safety, layer by layer: explanation/safety.md
      - Mutation testing: explanation/mutation-testing.md
      - Layout: explanation/layout.md
  - Benchmarks: benchmarks.md
