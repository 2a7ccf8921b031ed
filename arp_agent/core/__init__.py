"""The rules of the simulator, each written once, for the single robot and the fleet alike.

A robot is a :data:`~arp_agent.core.robots.ROBOT` record (one row, or one per robot of a
fleet), the world a tuple of arrays (:mod:`arp_agent.core.world_arrays`), planned routes a
bounded cache (:mod:`arp_agent.core.routes`). The rules are plain functions over them,
compiled by numba where it is installed, else run as Python (:mod:`arp_agent.core.jit`):

- :mod:`.planner`: the APF field of eq 1-3 and Algorithm 2, finished by a shortest path;
- :mod:`.navigation`: Algorithm 1: a decision's next cell, bumps, the move, detours;
- :mod:`.robots`: the battery (drain, charge), eq 10-11, a task's start;
- :mod:`.fuzzy`: Fig. 2's sets, Table 1's rules, eq 12's reward;
- :mod:`.decisions`: FQL (eq 4-9), QL and the baselines;
- :mod:`.episode`: the single robot's episodes.
"""
