"""``fleet train`` and ``fleet eval``: train our learners with checkpoints, evaluate greedily."""

from __future__ import annotations

import _thread
import argparse
import contextlib
import csv
import functools
import io
import shlex
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from fleet import limits
from fleet.cli import signals
from fleet.cli.args import (
    add_format_option,
    add_out_option,
    add_quiet_option,
    add_scenario_arguments,
    baseline_list,
    given_overrides,
    load_one,
    method_name,
    out_problems,
    positive_int,
    report_problems,
    seed_value,
)
from fleet.cli.progress import Progress
from fleet.outputs import OutputFolder, WriteFailed, write_text

STOP_GRACE = 2.0
"""Seconds a Ctrl-C of ``fleet train`` waits for the episode under way to end."""


def add_train_commands(commands: argparse._SubParsersAction) -> None:
    """Add ``train`` and ``eval`` to the ``fleet`` subcommands."""
    from fleet.experiments.fleet_runs import FLEET_METHODS

    trn = commands.add_parser(
        "train", help="train FQL or QL on a scenario: learning curve and checkpoints"
    )
    add_scenario_arguments(trn)
    help_text = (
        "episodes in all, counting a resumed checkpoint's (default: until "
        "training.successes per robot, at most training.max_episodes)"
    )
    trn.add_argument("--episodes", type=positive_int, metavar="N", help=help_text)
    add_out_option(
        trn, "folder for curve.csv, curve.png and checkpoint.npz (default: out/train/NAME)"
    )
    trn.add_argument("--resume", type=Path, metavar="CHECKPOINT", help="go on from a checkpoint")
    help_text = "every robot's learner, fql or ql (default: each robot's own policy)"
    trn.add_argument("--method", type=method_name, metavar="M", help=help_text)
    help_text = "the training's seed (default: the first of the scenario's seeds)"
    trn.add_argument("--seed", type=seed_value, metavar="N", help=help_text)
    trn.add_argument("--share", action="store_true", help="one table for all robots of a learner")
    help_text = "write the checkpoint every K episodes, and at the end (default: 10)"
    trn.add_argument(
        "--checkpoint-every", type=positive_int, default=10, metavar="K", help=help_text
    )
    help_text = (
        "also write each episode's return, share at D, depletions, steps, eps, waits and "
        "charges as TensorBoard event files into DIR (the [tensorboard] extra)"
    )
    trn.add_argument("--tensorboard", type=Path, metavar="DIR", help=help_text)
    add_quiet_option(trn)
    trn.set_defaults(handler=_cmd_train)

    evl = commands.add_parser(
        "eval", help="evaluate a checkpoint greedily against the baselines, on paired episodes"
    )
    add_scenario_arguments(evl)
    evl.add_argument("--checkpoint", type=Path, metavar="C", help="a trained fleet")
    help_text = "paired episodes per method (default: 20)"
    evl.add_argument("--episodes", type=positive_int, default=20, metavar="N", help=help_text)
    evl.add_argument(
        "--seed", type=seed_value, default=0, metavar="N", help="seed of the episodes (default: 0)"
    )
    help_text = (
        f"methods to compare with, of {', '.join(FLEET_METHODS)}, or 'none' "
        "(default: fis,threshold,reserve,oracle,random)"
    )
    evl.add_argument("--baselines", type=baseline_list, metavar="M1,M2", help=help_text)
    add_out_option(evl, "also write eval.csv")
    add_quiet_option(evl)
    add_format_option(evl, "eval.csv (with --out)")
    evl.set_defaults(handler=_cmd_eval)


def _cmd_train(args: argparse.Namespace) -> int:
    from fleet.experiments import train_command
    from fleet.experiments.checkpoint import CheckpointError
    from fleet.experiments.tensorboard_log import writer_problem

    if args.tensorboard is not None and (problem := writer_problem()):
        return report_problems([f"fleet train: {problem}"])
    scenario, problems = load_one(args.file, args.scenario, given_overrides(args))
    if problems:
        return report_problems(problems)
    options = {"method": args.method, "share": args.share, "episodes": args.episodes}
    if problems := limits.train_problems(scenario, where=str(args.file), **options):
        return report_problems(problems)
    seed = scenario.seeds[0] if args.seed is None and args.resume is None else args.seed
    out = args.out if args.out is not None else Path("out") / "train" / scenario.name
    if problems := out_problems(out) or _kept_checkpoint(out, args.resume):
        return report_problems(problems)
    if args.tensorboard is not None and (problems := out_problems(args.tensorboard)):
        return report_problems(problems)
    try:
        training, curve = train_command.start_training(
            scenario, args.method, seed, share=args.share, resume=args.resume
        )
    except CheckpointError as err:
        # A checkpoint's problems name it; a fresh training's are about the scenario's file.
        where = "" if args.resume is not None else f"{args.file}: "
        return report_problems([where + problem for problem in err.problems])
    if args.episodes is not None and args.episodes <= training.episodes:
        problem = (
            f"{args.resume}: has run {training.episodes} episodes already; --episodes counts "
            f"them too (episodes in all), so give more than {training.episodes}"
        )
        return report_problems([problem])
    bar = Progress("fleet train", "episode", quiet=args.quiet)
    bar.say(
        f"fleet train {args.file}: {scenario.name}, {training.method or 'own policies'}, "
        f"seed {training.seed}"
        + (f", from episode {training.episodes} of {args.resume}" if args.resume else "")
    )
    last = out / train_command.CHECKPOINT
    folder = OutputFolder(out, "fleet train", _resume_command(args, out, last))
    try:
        with folder.open(), _stop_after_episode() as stop, bar:
            report = train_command.train_scenario(
                training,
                curve,
                out,
                episodes=args.episodes,
                checkpoint_every=args.checkpoint_every,
                progress=bar,
                stop=stop,
                tensorboard=args.tensorboard,
            )
            if report.stopped:
                folder.stopped(f"interrupted after episode {report.training.episodes}")
    except (KeyboardInterrupt, WriteFailed) as stop:  # (a second Ctrl-C: the episode is lost)
        if isinstance(stop, WriteFailed):
            print(f"fleet train: {stop}; free some space, then {_go_on(last)}", file=sys.stderr)
            return 1
        return signals.stopped("fleet train", stop, _go_on(last))
    if report.stopped:
        print(
            f"fleet train: interrupted after episode {report.training.episodes}; go on with "
            f"--resume {report.checkpoint}",
            file=sys.stderr,
        )
        return 130
    print(train_command.format_report(report))
    return 0


def _go_on(checkpoint: Path) -> str:
    """How to go on with a training stopped before its end."""
    if checkpoint.exists():
        return f"go on with --resume {checkpoint}"
    return "it stopped before the first checkpoint: nothing to resume"


def _resume_command(args: argparse.Namespace, out: Path, checkpoint: Path) -> str:
    """The command that goes on with this training into ``out``, for an incomplete folder's
    marker: the same scenario and settings (``--method`` and ``--seed`` come from the
    checkpoint)."""
    words = ["fleet", "train", str(args.file)]
    words += ["--scenario", args.scenario] if args.scenario else []
    for override in given_overrides(args):
        words += ["--set", override]
    words += ["--share"] if args.share else []
    words += ["--episodes", str(args.episodes)] if args.episodes is not None else []
    words += ["--checkpoint-every", str(args.checkpoint_every)]
    words += ["--tensorboard", str(args.tensorboard)] if args.tensorboard is not None else []
    return shlex.join([*words, "--out", str(out), "--resume", str(checkpoint)])


def _kept_checkpoint(out: Path, resume: Path | None) -> list[str]:
    """The problem of a training that would write over another's checkpoint in ``out``."""
    from fleet.experiments.train_command import CHECKPOINT

    existing = out / CHECKPOINT
    if not existing.exists() or (resume is not None and resume.resolve() == existing.resolve()):
        return []
    return [f"{existing}: exists: go on with it with --resume {existing}, or choose another --out"]


@contextlib.contextmanager
def _stop_after_episode(grace: float = STOP_GRACE) -> Iterator[Callable[[], bool]]:
    """While entered, the first Ctrl-C asks training to stop after the episode under way (and
    write its checkpoint; the command then says so in one line); if that episode has not ended
    ``grace`` seconds later, or at a second Ctrl-C, it is interrupted at once (the last regular
    checkpoint stands)."""
    asked = False
    timer: threading.Timer | None = None

    def on_sigint(signum: int, frame: Any) -> None:
        nonlocal asked, timer
        if asked:
            raise signals.Interrupted(signum)
        asked = True
        timer = threading.Timer(grace, _thread.interrupt_main, (signal.SIGINT,))
        timer.daemon = True
        timer.start()

    def stop() -> bool:
        if timer is not None:  # (honoured: the episode ended in time)
            timer.cancel()
        return asked

    # Only the main thread may set a handler (elsewhere Ctrl-C reaches the main thread).
    installed = threading.current_thread() is threading.main_thread()
    before = signal.signal(signal.SIGINT, on_sigint) if installed else None
    try:
        yield stop
    finally:
        if timer is not None:
            timer.cancel()
        if installed:  # (the handler before may be None: set outside Python)
            signal.signal(signal.SIGINT, before or signal.SIG_DFL)


def _cmd_eval(args: argparse.Namespace) -> int:
    from fleet.experiments import evaluation
    from fleet.experiments.checkpoint import CheckpointError, load_checkpoint, training_from
    from fleet.experiments.sweep_results import number_text
    from fleet.outputs.parquet import Kind, write_parquet

    scenario, problems = load_one(args.file, args.scenario, given_overrides(args))
    if not problems:
        problems = limits.eval_problems(scenario, args.episodes, where=str(args.file))
    if not problems and args.out is not None:
        problems = out_problems(args.out)
    if problems:
        return report_problems(problems)
    training = None
    if args.checkpoint is not None:
        try:
            checkpoint = load_checkpoint(args.checkpoint, robots=len(scenario.robots))
            training = training_from(checkpoint, scenario, same_scenario=False)
        except CheckpointError as err:
            return report_problems(err.problems)
    baselines = args.baselines if args.baselines is not None else evaluation.BASELINES
    if training is None and not baselines:
        return report_problems(["fleet eval: nothing to evaluate: give --checkpoint or baselines"])
    with Progress("fleet eval", "episode", quiet=args.quiet) as bar:
        bar.start(args.episodes * ((training is not None) + len(baselines)))
        first = []
        if training is not None:
            tell = functools.partial(bar.advance, 1, "trained")
            first.append(
                evaluation.evaluate_training(
                    training, episodes=args.episodes, seed=args.seed, on_episode=tell
                )
            )
        rows = evaluation.compare(
            scenario, first, baselines, episodes=args.episodes, seed=args.seed, progress=bar
        )
    print(f"{scenario.name}: {args.episodes} paired episodes, seed {args.seed} (means)")
    columns = evaluation.columns_for(scenario)
    print(evaluation.format_table(rows, columns))
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        buffer = io.StringIO(newline="")
        writer = csv.writer(buffer)
        writer.writerow(["method", *columns])
        writer.writerows(
            [row.label, *(number_text(row.mean[key]) for key in columns)] for row in rows
        )
        print(f"wrote {write_text(args.out / 'eval.csv', buffer.getvalue())}")
        if args.format == "parquet":
            kinds: dict[str, Kind] = {"method": "str", **dict.fromkeys(columns, "float")}
            print(f"wrote {write_parquet(args.out / 'eval.csv', kinds)}")
    return 0
