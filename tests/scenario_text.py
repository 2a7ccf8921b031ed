"""Scenario YAML shared by the schema tests.

Line numbers matter: the tests' expected problems name them (``name`` is line 1, the station's
``chargers`` line 10, keys added after it start at line 11).
"""

BASE = """\
name: t
grid:
  size: 5
  obstacles: [[2, 0], [2, 1]]
robots:
  - start: [0, 0]
    destination: [4, 4]
stations:
  - position: [4, 0]
    chargers: 1
"""
