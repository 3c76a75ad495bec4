"""What the tests share besides fixtures: import it as ``from support.<module> import ...`` (tests/ is on
pytest's ``pythonpath``, pyproject.toml). Fixtures live in tests/conftest.py; test modules never import each
other nor conftest.

- :mod:`support.cli`: running ``spacectl ARGS`` in-process or as a real process (the ``cli`` fixture's
  machinery), the list of commands.
- :mod:`support.refusals`: ``refused(result, file, *unwritten)``, the contract of bad input (exit 2, one
  located line ``file:line:column: field: message``, no traceback, nothing written), its line in parts.
- :mod:`support.robots`: the shipped robots, the paper's initial configuration, random states, a Model's
  per-body table.
- :mod:`support.golden`: the paper's recorded metrics (baselines/paper.json, ``make baseline``) and the
  bit-level criterion the physics tests hold them to.
- :mod:`support.fake_runs`: a synthetic RunResult, its scenario document and provenance, for store tests.
- :mod:`support.pinocchio_frames`: Pinocchio's dynamics in spacectl's coordinates (the oracle of the
  dynamics and payload tests).
- :mod:`support.report_store`: a small run store of short paper cases for the report tests.
"""
