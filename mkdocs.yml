site_name: wbc — whole-body control with the skeleton algorithm
repo_url: ""
docs_dir: docs
theme:
  name: material
nav:
  - Home: index.md
  - Installation: installation.md
  - Concepts: concepts.md
  - Guides:
      - Summation mode: summation.md
      - QP mode and priorities: qp.md
      - "Bring your robot: URDF to controller": bring_your_robot.md
      - Your robot, any joint: robots.md
      - Extending a controller: extending.md
      - Real hardware, limits, faults: robustness.md
      - Humans and objects in the workspace: humans.md
      - "Humanoids on their feet: floating base, contacts, balance": humanoids.md
      - "Position-controlled robots: the velocity mode": position_controlled.md
      - Watching the robot: visualisation.md
      - "Example: compose a task stack": examples/compose_task_stack.md
      - "Example: switch modes": examples/switch_modes.md
      - "Example: master and slave": examples/master_slave.md
      - "Example: a custom potential": examples/custom_potential.md
      - "Example: your own robot": examples/custom_robot.md
      - "Example: HTML replay": examples/replay_to_html.md
      - "Example: a person reaching across": examples/human_reach.md
  - Theory: theory.md
  - Benchmarks: benchmarks.md
  - API reference: api.md
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false
            show_source: false
            show_root_heading: true
            members_order: source
            filters: ["!^_"]
