"""The ``fleet`` command line: ``reproduce``, ``validate``, ``sweep``, ``run``, ``train``, ``eval``
(each imports what it needs when it runs, so ``fleet validate`` loads no runner)."""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from fleet import limits
from fleet.cli import signals
from fleet.cli.args import (
    add_format_option,
    add_out_option,
    add_quiet_option,
    add_scenario_arguments,
    add_set_option,
    format_problems,
    given_overrides,
    load_one,
    method_list,
    method_name,
    out_problems,
    override_problems,
    positive_int,
    report_problems,
    seed_value,
)
from fleet.cli.progress import Progress
from fleet.cli.train import add_train_commands
from fleet.outputs import FolderBusy, OutputFolder, WriteFailed
from fleet.scenario.episodes import RedrawError
from fleet.scenario.file_text import missing_file

DEFAULT_SCENARIOS = Path("scenarios") / "paper.yaml"
"""``fleet reproduce``'s file when none is given, looked up in the working directory first."""

_REPO_SCENARIOS = Path(__file__).resolve().parents[2] / DEFAULT_SCENARIOS
"""The same file in the repository next to the package, for runs from anywhere else."""


def default_scenarios() -> Path:
    """``scenarios/paper.yaml`` of the working directory, else the repository's."""
    return DEFAULT_SCENARIOS if DEFAULT_SCENARIOS.is_file() else _REPO_SCENARIOS


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with its subcommands."""
    from arp_agent.policies.factory import METHODS
    from fleet import __version__
    from fleet.experiments.profiles import DEFAULT_PROFILE, PROFILES

    parser = argparse.ArgumentParser(
        prog="fleet", description="Autonomous recharging problem: scenarios and experiments."
    )
    parser.add_argument("--version", action="version", version=f"fleet {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    rep = commands.add_parser(
        "reproduce", help="run the paper's experiment and print Tables 2-5 beside the paper's"
    )
    help_text = f"scenario file (default: {DEFAULT_SCENARIOS})"
    rep.add_argument("file", nargs="?", type=Path, metavar="FILE", help=help_text)
    add_out_option(rep, "folder for results.csv and the figures (default: out)", Path("out"))
    rep.add_argument(
        "--seeds", type=positive_int, default=1, metavar="N", help="run seeds 0..N-1 (default: 1)"
    )
    help_text = f"comma-separated methods, of {', '.join(METHODS)} (default: all)"
    rep.add_argument("--methods", type=method_list, metavar="M1,M2", help=help_text)
    rep.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    add_format_option(rep, "results.csv")
    help_text = (
        "run each robot through the fleet env and the PettingZoo API (the same results, "
        "slower; by default a one-robot scenario runs on the single robot's own loop)"
    )
    rep.add_argument("--via-fleet", action="store_true", help=help_text)
    help_text = "make the runs on N local processes (the same results; default: 1)"
    rep.add_argument("--workers", type=positive_int, default=1, metavar="N", help=help_text)
    add_set_option(rep)
    help_text = (
        f"a named set of --set values, before any --set given ({', '.join(PROFILES)}; "
        f"default: {DEFAULT_PROFILE})"
    )
    rep.add_argument("--profile", default=DEFAULT_PROFILE, metavar="NAME", help=help_text)
    add_quiet_option(rep)
    rep.set_defaults(handler=_cmd_reproduce)

    val = commands.add_parser("validate", help="check scenario files without running them")
    help_text = "scenario or sweep files (YAML), each checked whole"
    val.add_argument("files", nargs="+", type=Path, metavar="FILE", help=help_text)
    add_set_option(val)
    val.set_defaults(handler=_cmd_validate)
    _add_sweep(commands)
    _add_run(commands)
    add_train_commands(commands)
    return parser


def _add_run(commands: argparse._SubParsersAction) -> None:
    """``fleet run FILE``: train one scenario, report its last episode, tables and figures."""
    from fleet.experiments.fleet_runs import FLEET_METHODS

    run = commands.add_parser(
        "run", help="run one scenario and write its episodes, metrics and figures"
    )
    add_scenario_arguments(run)
    add_out_option(run, "folder for the results (default: the scenario's outputs.dir)")
    help_text = "the run's seed (default: the first of the scenario's seeds)"
    run.add_argument("--seed", type=seed_value, metavar="N", help=help_text)
    help_text = f"every robot's method: {', '.join(FLEET_METHODS)} (default: each robot's own)"
    run.add_argument("--method", type=method_name, metavar="M", help=help_text)
    run.add_argument(
        "--animate",
        action="store_true",
        help="also write animation.gif and animation.svg (need pillow)",
    )
    add_quiet_option(run)
    add_format_option(run, "episodes.csv and robots.csv")
    run.set_defaults(handler=_cmd_run)


def _add_sweep(commands: argparse._SubParsersAction) -> None:
    """``fleet sweep FILE``: every combination of a sweep file's grid, one CSV row per run."""
    swp = commands.add_parser(
        "sweep", help="run every combination of a sweep file's grid, one CSV row per run"
    )
    swp.add_argument("file", type=Path, metavar="FILE", help="sweep file (YAML)")
    add_out_option(
        swp, "folder for results.csv, manifest.json and the figures (default: out/sweeps/NAME)"
    )
    help_text = "runs at once (default: the CPUs this process may use)"
    swp.add_argument("--workers", type=positive_int, metavar="N", help=help_text)
    help_text = "local: processes on this machine; ray: a Ray cluster (default: local)"
    swp.add_argument("--executor", choices=("local", "ray"), default="local", help=help_text)
    swp.add_argument("--address", metavar="A", help="a Ray cluster to join (--executor ray)")
    swp.add_argument(
        "--resume", action="store_true", help="go on with DIR's results: skip the runs there"
    )
    swp.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    add_quiet_option(swp)
    add_format_option(swp, "results.csv")
    swp.set_defaults(handler=_cmd_sweep)


def _cmd_validate(args: argparse.Namespace) -> int:
    from fleet.experiments.sweep_spec import is_sweep_file, load_sweep
    from fleet.scenario.loader import ScenarioError, load_scenarios

    overrides = given_overrides(args)
    if bad := override_problems(overrides):
        return report_problems(bad)
    status = 0
    for path in args.files:
        try:
            if missing := missing_file(path):
                status = report_problems(missing)
            elif not is_sweep_file(path):
                print(f"{path}: {len(load_scenarios(path, overrides))} scenarios OK")
            elif overrides:
                status = report_problems([f"{path}: a sweep file: --set is for scenario files"])
            else:
                print(f"{path}: a sweep of {len(load_sweep(path).runs)} runs OK")
        except ScenarioError as err:
            status = report_problems(err.problems)
    return status


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from arp_agent.runner import METHODS
    from fleet.experiments.executors import ExecutorError
    from fleet.experiments.profiles import PROFILES, profile_problem
    from fleet.experiments.reproduce import load_reproduction, reproduce
    from fleet.reports.tables import format_report
    from fleet.scenario.loader import ScenarioError

    path = args.file if args.file is not None else default_scenarios()
    if problem := _workers_problem(args.workers) or profile_problem(args.profile):
        return report_problems([problem])
    overrides = PROFILES[args.profile] + given_overrides(args)
    if problems := missing_file(path) or override_problems(overrides) or out_problems(args.out):
        return report_problems(problems)
    methods = args.methods or METHODS
    try:  # (every refusal before the banner: one line and nothing else)
        scenarios = load_reproduction(
            path, args.seeds, methods, overrides, via_fleet=args.via_fleet
        )
    except ScenarioError as err:
        return report_problems(err.problems)
    bar = Progress("fleet reproduce", "run", quiet=args.quiet)
    bar.say(f"fleet reproduce {path}: {len(methods)} methods x {args.seeds} seed(s)")
    folder = OutputFolder(args.out, "fleet reproduce")
    try:
        with folder.open(), bar:
            report = reproduce(
                path,
                args.out,
                args.seeds,
                methods,
                figures=not args.no_figures,
                progress=bar,
                overrides=overrides,
                via_fleet=args.via_fleet,
                workers=args.workers,
                profile=args.profile,
                scenarios=scenarios,
                parquet=args.format == "parquet",
            )
    except ExecutorError as err:  # a worker process died (killed, out of memory)
        print(f"fleet reproduce: {err}; {folder.left()}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as stop:
        return signals.stopped("fleet reproduce", stop, folder.left())
    except WriteFailed as err:
        print(f"fleet reproduce: {err}; {folder.left()}: {_AGAIN}", file=sys.stderr)
        return 1
    print(format_report(report))
    return 0


def _workers_problem(workers: int | None) -> str | None:
    """The line refusing more local ``--workers`` than :data:`fleet.limits.WORKERS`."""
    return limits.option_problem(workers, limits.WORKERS, "--workers") if workers else None


_GO_ON = "go on with --resume"
_AGAIN = "free some space and run it again"


def _cmd_sweep(args: argparse.Namespace) -> int:
    from fleet.experiments import executors
    from fleet.experiments.sweep import not_resumed, run_sweep
    from fleet.experiments.sweep_results import RESULTS
    from fleet.experiments.sweep_spec import load_sweep
    from fleet.scenario.loader import ScenarioError

    if args.address and args.executor != "ray":
        return report_problems(["fleet sweep: --address is for --executor ray"])
    try:
        sweep = load_sweep(args.file)
        if args.executor == "ray":
            executors.import_ray()
    except ScenarioError as err:
        return report_problems(err.problems)
    except executors.ExecutorError as err:
        return report_problems([f"fleet sweep: {err}"])
    if args.address and (problem := executors.unreachable(args.address)):  # nothing written yet
        return report_problems([f"fleet sweep: cannot start Ray at {args.address}: {problem}"])
    out = args.out if args.out is not None else Path("out") / "sweeps" / sweep.name
    if problems := out_problems(out):
        return report_problems(problems)
    if problem := not_resumed(out, args.resume):  # (before the banner: nothing is started)
        return report_problems([problem])
    if args.executor == "local" and (problem := _workers_problem(args.workers)):
        return report_problems([problem])
    workers = min(args.workers or len(os.sched_getaffinity(0)), len(sweep.runs))
    bar = Progress("fleet sweep", "run", quiet=args.quiet)
    bar.say(
        f"fleet sweep {args.file}: {len(sweep.runs)} runs, {workers} {args.executor} "
        f"worker(s), results in {out / RESULTS}"
    )
    if same := sweep.share_changes_nothing_for:
        print(
            f"fleet sweep: note: share: true changes nothing for {', '.join(same)} (no table "
            "to share): their runs are the ones they would be without it",
            file=sys.stderr,
        )
    try:
        with bar:
            report = run_sweep(
                sweep,
                out,
                executor=args.executor,
                workers=workers,
                address=args.address,
                resume=args.resume,
                progress=bar,
                parquet=args.format == "parquet",
            )
    except ScenarioError as err:
        return report_problems(err.problems)
    except executors.ExecutorUnavailable as err:  # before any run: no results file, manifest failed
        return report_problems([f"fleet sweep: {err}"])
    except executors.ExecutorError as err:
        print(f"fleet sweep: {err}; the rows written stand: {_GO_ON}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as stop:
        return signals.stopped("fleet sweep", stop, f"the rows written stand: {_GO_ON}")
    except WriteFailed as err:
        print(
            f"fleet sweep: {err}; the rows written stand: free some space, then {_GO_ON}",
            file=sys.stderr,
        )
        return 1
    print(
        f"fleet sweep: {report.done} runs made, {report.skipped} already there, "
        f"{len(report.failed)} failed: {out / RESULTS}",
        file=sys.stderr,
    )
    for run, error in report.failed:
        print(f"failed: {run.run_id} {run.cell}: {error}", file=sys.stderr)
    if not args.no_figures and _draw_sweep_figures(args.file, out, failed=len(report.failed)):
        return 1
    return 1 if report.failed else 0


def _draw_sweep_figures(file: Path, out: Path, failed: int) -> int:
    """The sweep's figures, drawn in its folder locked and marked again (still incomplete if
    ``failed`` runs failed); 1 if a figure could not be written, else 0."""
    from fleet.experiments.sweep_results import RESULTS
    from fleet.reports.scheduling_plots import plot_scheduling
    from fleet.reports.sweep_plots import plot_contention

    folder = OutputFolder(out, "fleet sweep", f"fleet sweep {file} --out {out} --resume")
    try:
        with folder.open():
            figures = plot_scheduling(out / RESULTS, out) or plot_contention(out / RESULTS, out)
            if failed:
                folder.stopped(f"{failed} of its runs failed")
    except WriteFailed as err:
        print(
            f"fleet sweep: {err}; the rows stand: free some space, then {_GO_ON}", file=sys.stderr
        )
        return 1
    names = ", ".join(path.name for path in figures)
    none = "no figures: no tasks.rate or robots.count axis"
    print(f"figures in {out}: {names}" if figures else none)
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    from fleet.experiments import run_command

    started = time.perf_counter()
    if args.animate and not run_command.pillow_available():
        return report_problems(["fleet run: --animate needs pillow (pip install pillow)"])
    scenario, problems = load_one(args.file, args.scenario, given_overrides(args))
    if scenario is None:
        return report_problems(problems)
    animate = args.animate or scenario.outputs.animate
    if problems := limits.run_problems(
        scenario, method=args.method, animate=animate, where=str(args.file)
    ):
        return report_problems(problems)
    if animate and not run_command.pillow_available():
        print(
            f"fleet run: {args.file} asks for an animation, which needs pillow: skipped",
            file=sys.stderr,
        )
        animate = False
    seed = args.seed if args.seed is not None else scenario.seeds[0]
    out = args.out if args.out is not None else Path(scenario.outputs.dir)
    if problems := out_problems(out):
        return report_problems(problems)
    bar = Progress("fleet run", "episode", quiet=args.quiet)
    bar.say(f"fleet run {args.file}: {scenario.name}, {args.method or 'own policies'}, seed {seed}")
    folder = OutputFolder(out, "fleet run")
    try:
        with folder.open():
            with bar:
                report = run_command.run_scenario(scenario, args.method, seed, progress=bar)
            parquet = args.format == "parquet"
            run_command.write_outputs(report, out, animate=animate, parquet=parquet)
    except KeyboardInterrupt as stop:
        return signals.stopped("fleet run", stop, folder.left())
    except WriteFailed as err:
        print(f"fleet run: {err}; {folder.left()}: {_AGAIN}", file=sys.stderr)
        return 1
    print(run_command.format_summary(report, out, time.perf_counter() - started))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``fleet`` command with ``argv`` (default: ``sys.argv[1:]``); return the exit code.

    A signal (SIGINT, SIGTERM) stops it at once with one line and ``128 + signal`` (130 for
    Ctrl-C); a file it cannot write (a full disk) is one line and 1; a folder another command
    is writing in, or an episode that could not be redrawn, one line and 2. The commands say
    more where they know it (how to resume)."""
    with signals.interrupting():
        command, args = "fleet", None
        try:
            args = build_parser().parse_args(argv)
            command = f"fleet {args.command}"
            if problems := limits.env_problems() or format_problems(args, command):
                return report_problems(problems)
            return int(args.handler(args))
        except KeyboardInterrupt as stop:
            return signals.stopped(command, stop)
        except WriteFailed as err:
            print(f"{command}: {err}", file=sys.stderr)
            return 1
        except FolderBusy as busy:
            return report_problems(busy.problems)
        except RedrawError as err:  # (a reset's draws all failed; the load-time draw did not)
            where = getattr(args, "file", None) or command
            return report_problems([f"{where}: episode.redraw: at a reset, {err}"])


if __name__ == "__main__":
    raise SystemExit(main())
