"""Memory: the peak of a 1,024-robot run on 64x64, and the size of the QL table.

Each is measured in a fresh subprocess of its own (``python -m benchmarks.memory fleet|ql``),
so nothing the suite loaded before counts. The peak is the process's peak resident set,
``VmHWM`` of ``/proc/self/status`` (what ``getrusage(RUSAGE_SELF).ru_maxrss`` gives too,
except that ``ru_maxrss`` inherits the parent's peak: see :func:`peak_kib`), read after the
imports (then after loading numba and the compiled planner, which the env's first plan would
load), after building the env and after stepping it: the differences are what each added.
The QL table is ``QTable().q.nbytes`` (what it reserves) and, from ``/proc/self/pagemap``,
the memory its pages hold when new and after a QL training run on the paper's first scenario
(``np.zeros`` maps pages lazily: only the pages of states written are ever backed by memory)."""

from __future__ import annotations

import json
import mmap
import os
import resource
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
"""The checkout the subprocess imports from (put first on its path)."""


def peak_kib() -> int:
    """Peak resident set of this process image so far, KiB: ``VmHWM`` of
    ``/proc/self/status``, else ``ru_maxrss``. Not ``ru_maxrss`` first: Linux carries the
    parent's peak over into a child across fork and exec, so a child of a big suite would
    report the suite's peak."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1])
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # KiB on Linux


def resident_kib(array: np.ndarray) -> int | None:
    """KiB of ``array``'s data held in memory of its own: pages present and mapped only here
    (``/proc/self/pagemap`` bits 63 and 56), so the shared zero page that reads of untouched
    memory map does not count, but a whole huge page that one write faults in does. ``None``
    where pagemap cannot be read (not Linux)."""
    page = mmap.PAGESIZE
    first = array.ctypes.data // page
    last = (array.ctypes.data + array.nbytes - 1) // page
    try:
        with open("/proc/self/pagemap", "rb") as pagemap:
            pagemap.seek(8 * first)
            entries = np.frombuffer(pagemap.read(8 * (last - first + 1)), dtype="<u8")
    except OSError:
        return None
    own = (entries >> np.uint64(63)) & (entries >> np.uint64(56)) & np.uint64(1)
    return int(own.sum()) * page // 1024


def fleet_peak(robots: int, env_steps: int, seed: int) -> dict[str, Any]:
    """In this process: the peak after the imports, after building a ``robots``-robot 64x64
    env and after ``env_steps`` steps of it with random actions."""
    from benchmarks.fleet_step import Case, make_scenario, run, warm
    from fleet.env import FleetEnv

    python = peak_kib()
    warm()  # numba and the compiled planner, which a long run loads early
    before = peak_kib()
    rng = np.random.default_rng(seed)
    case = Case(64, robots, obstacles=round(0.2 * 64 * 64), stations=4, chargers=4)
    env = FleetEnv(make_scenario(case, rng))
    env.reset(seed=seed)
    built = peak_kib()
    robot_steps = run(env, rng, env_steps * robots)[0]
    return {
        "robots": robots,
        "robot_steps": robot_steps,
        "peak_kib_after_python_imports": python,
        "peak_kib_after_imports": before,
        "peak_kib_after_build": built,
        "peak_kib_after_run": peak_kib(),
    }


def ql_table(seed: int) -> dict[str, Any]:
    """In this process: the QL table's reserved bytes, and its resident KiB new and after a
    training run (in a process of its own: a table allocated where freed memory is reused
    comes back zeroed by hand, every page touched)."""
    from arp_agent.policies.ql import QTable
    from fleet.experiments.fleet_runs import train
    from fleet.scenario.loader import load_scenarios
    from fleet.scenario.model import Scenario

    fresh = QTable()
    new = resident_kib(fresh.q)
    scenario: Scenario = load_scenarios(ROOT / "scenarios" / "paper.yaml")[0]
    trained = train(scenario, "ql", seed).policies["robot_0"].table  # type: ignore[attr-defined]
    return {
        "ql_nbytes": fresh.q.nbytes,
        "ql_resident_kib_new": new,
        "ql_resident_kib_trained": resident_kib(trained.q),
        "ql_trained_on": scenario.name,
        "ql_states_visited": int(np.count_nonzero(trained.q.any(axis=-1))),
    }


def measure(kind: str, *args: int, timeout: float = 300.0) -> dict[str, Any]:
    """``fleet_peak(*args)`` (``kind`` ``fleet``) or ``ql_table(*args)`` (``ql``) in a fresh
    interpreter, this checkout first on its path."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))
    command = [sys.executable, "-m", "benchmarks.memory", kind, *map(str, args)]
    done = subprocess.run(
        command, capture_output=True, text=True, env=env, cwd=ROOT, timeout=timeout, check=True
    )
    return json.loads(done.stdout)


if __name__ == "__main__":
    probes = {"fleet": fleet_peak, "ql": ql_table}
    print(json.dumps(probes[sys.argv[1]](*(int(arg) for arg in sys.argv[2:]))))
