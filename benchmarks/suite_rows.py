"""The suite's figures as rows: each measurement against its target and the floor.

Targets are the issue's. A target is met or missed only where this run measured what it
names; a quick run that measures less (fewer scenarios reproduced) says missed only when even
the part it measured is over the target, and otherwise nothing.
"""

from __future__ import annotations

import statistics
from typing import TYPE_CHECKING

from benchmarks.dispatch_speed import CASE, TARGET, ratios
from benchmarks.fleet_step import Figure
from benchmarks.peers import LABELS, PeerRate
from benchmarks.report import Row
from benchmarks.station_visit import VisitCost
from benchmarks.throughput import Rate

if TYPE_CHECKING:
    from benchmarks.suite import Results

MIB = 1024 * 1024

FLEET_TARGET = 200_000
"""Robot-steps/s of the fleet env at n = 16 on 10x10."""
FLOOR_TARGET = 5.0
"""At most this many times the floor's cost per robot-step, at n = 16 on 10x10."""
FLAT_TARGET = 1.5
"""Per-robot cost at n = 1,024 over n = 16, on 64x64."""
DECISION_TARGET = 100_000
"""FQL decisions/s for 16 robots."""
REPRODUCE_TARGET = 1.0
"""Seconds of ``fleet reproduce``'s runs."""


def rows_of(results: Results) -> list[Row]:
    """Every row the results allow, in the printed order: ours first, then the references."""
    fleet = fleet_rows(results.fleet, results.floor)
    # The drawn-ahead figures go right after the rows of the target's case they repeat.
    ours = [i + 1 for i, r in enumerate(fleet) if r.key.startswith("fleet_10x10_n16")]
    after = ours[-1] if ours else len(fleet)
    return [
        *fleet[:after],
        *pair_rows(results.pairs),
        *ahead_rows(results.ahead),
        *shape_rows(results.shaped),
        *shape_ratio_rows(results.fleet, results.shaped),
        *fleet[after:],
        *first_episode_rows(results.first),
        *decision_rows(results),
        *reproduce_rows(results),
        *results.sweep,
        *memory_rows(results.memory),
        *floor_rows(results.floor, results.numpy),
        *visit_rows(results.visit),
        *dispatch_rows(results.dispatch),
        *peer_rows(results.peers, results.fleet, results.floor),
    ]


def pair_rows(pairs: list[tuple[Rate, Rate]]) -> list[Row]:
    """The target's ratio again from windows of the fleet env and the floor in turn: the
    median pair, and the spread of all, which is how far one ratio can move with the load.
    Shown beside the judged ratio, not judged (the rounds compare on that one)."""
    if not pairs:
        return []
    ratios = sorted(fleet.us_per_robot_step / floor.us_per_robot_step for fleet, floor in pairs)
    return [
        Row(
            "fleet_10x10_n16_vs_floor_pairs",
            f"  the same, {len(pairs)} pairs of windows in turn",
            statistics.median(ratios),
            "x floor (median)",
            note=f"each pair's ratio, lowest to highest: {', '.join(f'{r:.2f}' for r in ratios)}",
        )
    ]


def ahead_rows(ahead: list[Rate]) -> list[Row]:
    """The target's case with the actions drawn before the timed window, on both envs: the
    ratio with less of the driver in it. Shown beside the target's, not judged."""
    fleet = next((r for r in ahead if r.env == "fleet"), None)
    floor = next((r for r in ahead if r.env == "floor"), None)
    if fleet is None:
        return []
    ratio = fleet.us_per_robot_step / floor.us_per_robot_step if floor else None
    rows = [
        Row(
            "fleet_10x10_n16_drawn_ahead",
            "  the same, actions drawn ahead",
            fleet.per_second,
            "robot-steps/s",
            floor=ratio,
            note="the driver's per-step rng.integers left out (benchmarks.fleet_step."
            "DrawnAhead)" + (", on both envs" if floor else ""),
        )
    ]
    if ratio is not None:
        rows.append(
            Row("fleet_10x10_n16_drawn_ahead_vs_floor", "  its cost / floor's", ratio, "x floor")
        )
    return rows


SHAPE_VARIANTS: tuple[tuple[str, bool], ...] = (("fleet", False), ("fleet", True), ("step", False))
"""The floors at the target case's shape, in the suite's order: (the floor's ``infos``,
actions drawn ahead)."""


def shape_rows(shaped: list[Rate]) -> list[Row]:
    """The floor at the target case's shape (its agents leaving step by step as the fleet
    env's robots did, replayed), in :data:`SHAPE_VARIANTS`' order: with the fleet env's
    infos, then also with the actions drawn ahead, then with the floor's own one-key infos.
    Each is the most an env with those dicts reaches here, and comes with what a robot-step
    at the target's rate leaves for the rules after them (negative: nothing, even with no
    rules). Judged on nothing."""
    budget = 1e6 / FLEET_TARGET
    rows = []
    for r, (infos, ahead) in zip(shaped, SHAPE_VARIANTS, strict=False):
        key = f"floor_{r.grid}_n{r.n}_shape" + ("_drawn_ahead" if ahead else "")
        note = ""
        if ahead:
            label = "  the same, actions drawn ahead"
        elif infos == "fleet":
            mean = r.robot_steps / r.env_steps
            label = f"ref: dict floor, {r.grid} n={r.n}'s robots a step ({mean:.1f})"
            note = (
                "no rules: the dict API and the driver alone, the agents leaving as the fleet "
                "env's robots did in a recorded run, with FleetEnv's info keys "
                "(benchmarks.floor_env, episodes=..., infos='fleet')"
            )
        else:
            key += "_" + infos + "_infos"
            label = "  the same, the floor's one-key infos"
        rows += [
            Row(key, label, r.per_second, "robot-steps/s", note=note),
            Row(
                key + "_left_for_rules",
                f"  {budget:g} us (a robot-step at {FLEET_TARGET:,}/s) less its cost",
                budget - r.us_per_robot_step,
                "us/robot-step",
                note="what the target leaves for every rule (collisions, stations, SimPy, "
                "routes, observations) after these dicts and this driver"
                if note
                else "",
            ),
        ]
    return rows


def shape_ratio_rows(fleet: list[Rate], shaped: list[Rate]) -> list[Row]:
    """The target case's cost over the floor's at its own shape (its robots a step replayed,
    the floor's one-key infos): the judged ratio less what stepping fewer robots a step than
    the floor's 16 costs every env. Shown beside the judged ratio, not judged (the rounds
    compare on that one)."""
    by_variant = dict(zip(SHAPE_VARIANTS, shaped, strict=False))
    bare = by_variant.get(("step", False))
    ours = next((r for r in fleet if (r.grid, r.n) == (bare.grid, bare.n)), None) if bare else None
    if bare is None or ours is None:
        return []
    return [
        Row(
            f"fleet_{ours.grid}_n{ours.n}_vs_floor_shape",
            f"FleetEnv.step {ours.grid} n={ours.n} / floor at its robots a step",
            ours.us_per_robot_step / bare.us_per_robot_step,
            "x floor cost",
            note="against the floor replaying this case's robots a step with its one-key infos",
        )
    ]


def by_case(rates: list[Rate]) -> dict[tuple[str, int], Rate]:
    return {(r.grid, r.n): r for r in rates}


def fleet_rows(fleet: list[Rate], floor: list[Rate]) -> list[Row]:
    """Robot-steps/s of each case, and the two targets they set: the floor and flatness."""
    floors = by_case(floor)
    rows = []
    for r in fleet:
        base = floors.get((r.grid, r.n))
        ratio = r.us_per_robot_step / base.us_per_robot_step if base else None
        main = (r.grid, r.n) == ("10x10", 16)
        rows.append(
            Row(
                f"fleet_{r.grid}_n{r.n}",
                f"FleetEnv.step {r.grid} n={r.n}",
                r.per_second,
                "robot-steps/s",
                f">= {FLEET_TARGET:,}" if main else "",
                r.per_second >= FLEET_TARGET if main else None,
                ratio,
            )
        )
        if main and ratio is not None:
            rows.append(
                Row(
                    "fleet_10x10_n16_vs_floor",
                    "FleetEnv.step 10x10 n=16 / floor",
                    ratio,
                    "x floor cost",
                    f"<= {FLOOR_TARGET:g}",
                    ratio <= FLOOR_TARGET,
                )
            )
    cases = by_case(fleet)
    reference = cases.get(("64x64", 16))
    for n in (256, 1024):
        other = cases.get(("64x64", n))
        if reference and other:
            ratio = other.us_per_robot_step / reference.us_per_robot_step
            rows.append(
                Row(
                    f"flat_64x64_n{n}_vs_n16",
                    f"per-robot cost 64x64 n={n} / n=16, timed windows",
                    ratio,
                    "x n=16",
                    "",
                    None,
                    note=f"resets in the timed window: n=16 {reference.resets}, n={n} "
                    f"{other.resets}: warm caches against a first episode (see the next rows)",
                )
            )
    return rows


def first_episode_rows(first: list[Figure]) -> list[Row]:
    """Per-robot cost over fresh fleets' first episodes, n = 1,024 against n = 16: the
    flatness target, with the phase of the run the same at both sizes."""
    cases = {f.n: f for f in first}
    rows = [
        Row(
            f"first_episode_64x64_n{f.n}",
            f"first episodes 64x64 n={f.n}",
            f.us_per_robot_step,
            "us/robot-step",
            "",
            None,
            note=f"{f.resets} fresh fleet(s), {f.robot_steps:,} robot-steps, "
            f"{f.moves / f.robot_steps:.0%} moved",
        )
        for f in first
    ]
    if 16 in cases and 1024 in cases:
        ratio = cases[1024].us_per_robot_step / cases[16].us_per_robot_step
        rows.append(
            Row(
                "flat_64x64_n1024_vs_n16",
                "per-robot cost 64x64 n=1024 / n=16, first episodes",
                ratio,
                "x n=16",
                f"<= {FLAT_TARGET:g}",
                ratio <= FLAT_TARGET,
            )
        )
    return rows


def decision_rows(results: Results) -> list[Row]:
    """FQL decisions/s; the target holds for the recorded percepts (the cold case has none)."""
    rows = []
    for d in results.decisions:
        recorded = "uniform" not in d.label
        rows.append(
            Row(
                "decisions_fql_n16_" + d.label.replace(",", "").replace(" ", "_"),
                f"FQL act+learn n={d.robots}, {d.label}",
                d.per_second,
                "decisions/s",
                f">= {DECISION_TARGET:,}" if recorded else "",
                d.per_second >= DECISION_TARGET if recorded else None,
                note="policies only: percepts precomputed from a recorded run, no env"
                if d is results.decisions[0]
                else "",
            )
        )
    return rows


def reproduce_rows(results: Results) -> list[Row]:
    r = results.reproduce
    if r is None:
        return []
    met = r.seconds < REPRODUCE_TARGET if r.complete else (False if r.seconds >= 1 else None)
    rows = [
        Row(
            "reproduce_seconds",
            f"fleet reproduce compute ({r.scenarios}/{r.of} scenarios)",
            r.seconds,
            "s",
            f"< {REPRODUCE_TARGET:g}",
            met,
            note=f"{r.runs} runs: {len(r.methods)} methods x seed 0, no figures, in a fresh "
            f"process: the runs {r.run_seconds:.2f} s + the compiled loop's start (numba's import "
            f"and first call) {r.start_seconds:.2f} s; loading the YAML {r.load_seconds:.2f} s "
            "not included",
        )
    ]
    if r.parallel is not None:
        workers, seconds = r.parallel
        rows.append(
            Row(
                "reproduce_wall_seconds_parallel",
                f"  the same runs, --workers {workers}",
                seconds,
                "s wall",
                "",
                None,
                note="wall time on that many processes, not compute: not the target's figure",
            )
        )
    return rows


def memory_rows(memory: dict) -> list[Row]:
    """The 1,024-robot run's peak, and the QL table reserved and resident."""
    if not memory:
        return []
    kib = 1024
    added = memory["peak_kib_after_run"] - memory["peak_kib_after_imports"]
    trained = memory["ql_resident_kib_trained"]
    return [
        Row(
            "memory_peak_64x64_n1024",
            "peak memory, 64x64 n=1024 run",
            memory["peak_kib_after_run"] / kib,
            "MiB peak RSS",
            note=f"VmHWM of a fresh process; {memory['robot_steps']:,} robot-steps; after imports "
            f"{memory.get('peak_kib_after_python_imports', 0) / kib:.0f} MiB, with numba and the "
            f"compiled planner {memory['peak_kib_after_imports'] / kib:.0f} MiB, after building "
            f"the env {memory['peak_kib_after_build'] / kib:.0f} MiB",
        ),
        Row("memory_added_64x64_n1024", "  of which env + run", added / kib, "MiB peak RSS"),
        Row("ql_table_nbytes", "QL table, QTable().q.nbytes", memory["ql_nbytes"] / MIB, "MiB"),
        Row(
            "ql_table_resident_trained",
            "QL table resident after training",
            None if trained is None else trained / kib,
            "MiB pagemap",
            note=f"trained on {memory['ql_trained_on']}: {memory['ql_states_visited']} states "
            f"written; new table {memory['ql_resident_kib_new']} KiB",
        ),
    ]


def floor_rows(floor: list[Rate], numpy: list[dict]) -> list[Row]:
    """The references: the dict floor (x floor 1 by definition) and the numpy step."""
    rows = [
        Row(
            f"floor_{r.grid}_n{r.n}",
            f"ref: dict floor {r.grid} n={r.n}",
            r.per_second,
            "robot-steps/s",
            floor=1.0,
        )
        for r in floor
    ]
    floors = by_case(floor)
    for m in numpy:
        us = 1e6 * m["seconds"] / m["robot_steps"]
        base = floors.get((m["grid"], m["n"]))
        rows.append(
            Row(
                f"numpy_{m['grid']}_n{m['n']}",
                f"ref: numpy step {m['grid']} n={m['n']}",
                m["robot_steps"] / m["seconds"],
                "robot-steps/s",
                floor=us / base.us_per_robot_step if base else None,
            )
        )
    return rows


def peer_rows(peers: list[PeerRate], fleet: list[Rate], floor: list[Rate]) -> list[Row]:
    """The peers measured in this run (:mod:`benchmarks.peers`), each against our floor at
    its fleet size on 10x10, and our env's rate over POGEMA's at n = 16: the target's
    "ahead of POGEMA", measured on one machine. Judged on nothing (the target is the rate)."""
    floors, ours = by_case(floor), by_case(fleet)
    rows = []
    for p in peers:
        label = f"peer: {LABELS[p.peer]} n={p.n}"
        if p.error:
            rows.append(Row(f"peer_{p.peer}_n{p.n}", label, None, "robot-steps/s", note=p.error))
            continue
        base = floors.get(("10x10", p.n))
        ratio = 1e6 * p.seconds / p.robot_steps / base.us_per_robot_step if base else None
        active = p.active_robot_steps / p.seconds
        note = f"{p.version}, measured here; of agents on their way {active:,.0f}/s"
        rows.append(
            Row(
                f"peer_{p.peer}_n{p.n}",
                label,
                p.per_second,
                "robot-steps/s",
                floor=ratio,
                note=note if p.active_robot_steps != p.robot_steps else "",
            )
        )
        mine = ours.get(("10x10", p.n))
        if p.peer in ("pogema", "pogema_core") and mine is not None:
            rows.append(
                Row(
                    f"fleet_10x10_n{p.n}_over_pogema",
                    f"  FleetEnv.step 10x10 n={p.n} / this",
                    mine.per_second / p.per_second,
                    "x its rate",
                    note="both measured in this run, the same driver",
                )
            )
    return rows


def visit_rows(visit: VisitCost | None) -> list[Row]:
    """One station visit, ours and SimPy's bare cycle: what the stations' bookkeeping costs
    beyond SimPy (the issue quotes SimPy at about 5 us a cycle on its machine)."""
    if visit is None:
        return []
    return [
        Row(
            "station_visit_us",
            "ref: one station visit (arrive, 6 ticks, leave)",
            visit.ours_us,
            "us/visit",
            note=f"best of the repeats of {visit.visits:,} visits (benchmarks.station_visit)",
        ),
        Row(
            "station_visit_bare_simpy_us",
            "ref: the bare SimPy cycle on the same ticks",
            visit.bare_us,
            "us/visit",
        ),
    ]


def dispatch_rows(rates: dict[str, list[float]]) -> list[Row]:
    """A lifelong fleet with a task stream and a dispatcher against the same fleet with its
    own tasks, side by side (:mod:`benchmarks.dispatch_speed`)."""
    if not rates:
        return []
    rows = [
        Row(
            "dispatch_own",
            f"{CASE.grid} n={CASE.robots} lifelong, own tasks",
            statistics.median(rates["own"]),
            "robot-steps/s",
            note="median of the rounds, side by side with the rows below",
        )
    ]
    for variant, ratio in ratios(rates).items():
        rows.append(
            Row(
                f"dispatch_{variant}_ratio",
                f"the same fleet, a task stream and {variant}",
                ratio,
                "x own",
                target=f">= {TARGET}",
                met=ratio >= TARGET,
            )
        )
    return rows


def ours_by_n(results: Results) -> dict[str, dict[int, float]]:
    """Our robot-steps/s by fleet size, for the peers block: 10x10 at n = 1 and 16, 64x64 at
    n = 1,024 (the issue's sizes)."""

    def pick(rates: list[Rate]) -> dict[int, float]:
        cases = by_case(rates)
        wanted = (("10x10", 1), ("10x10", 16), ("64x64", 1024))
        return {n: cases[(g, n)].per_second for g, n in wanted if (g, n) in cases}

    numpy = {m["n"]: m["robot_steps"] / m["seconds"] for m in results.numpy}
    return {
        "fleet env (ours)": pick(results.fleet),
        "bare-API floor (ours)": pick(results.floor),
        "numpy step (ours)": numpy,
    }
