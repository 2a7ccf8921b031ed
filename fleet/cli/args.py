"""The ``fleet`` commands' shared arguments and problem reporting: one line per problem on
stderr, exit status :data:`EXIT_PROBLEMS`."""

from __future__ import annotations

import argparse
import contextlib
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from fleet.outputs.lock import FolderBusy, holder

if TYPE_CHECKING:
    from fleet.scenario.model import Scenario

EXIT_PROBLEMS = 2
"""Exit status for unusable input, the same as argparse's for bad arguments."""


def positive_int(text: str) -> int:
    """argparse type: a whole number >= 1."""
    return _whole_number(text, least=1)


def _whole_number(text: str, least: int) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if value < least:
        raise argparse.ArgumentTypeError(f"must be >= {least}, got {value}")
    return value


def method_list(text: str) -> tuple[str, ...]:
    """argparse type: comma-separated method names, each one of ``METHODS``."""
    from arp_agent.runner import METHODS

    return _methods(text, METHODS)


def fleet_method_list(text: str) -> tuple[str, ...]:
    """argparse type: comma-separated fleet methods (``METHODS`` and the joint ones)."""
    from fleet.experiments.fleet_runs import FLEET_METHODS

    return _methods(text, FLEET_METHODS)


def baseline_list(text: str) -> tuple[str, ...]:
    """argparse type: :func:`fleet_method_list`, or ``none`` for no method."""
    return () if text.strip().lower() == "none" else fleet_method_list(text)


def _methods(text: str, known: tuple[str, ...]) -> tuple[str, ...]:
    chosen = tuple(m.strip().lower() for m in text.split(",") if m.strip())
    unknown = [m for m in chosen if m not in known]
    if not chosen or unknown:
        raise argparse.ArgumentTypeError(
            f"unknown method(s) {unknown or [text]}; choose from {','.join(known)}"
        )
    if twice := sorted({m for m in chosen if chosen.count(m) > 1}):
        raise argparse.ArgumentTypeError(f"method(s) {twice} given twice; name each once")
    return chosen


def method_name(text: str) -> str:
    """argparse type: one fleet method's name (``METHODS`` and the joint ones)."""
    from fleet.experiments.fleet_runs import FLEET_METHODS

    method = text.strip().lower()
    if method not in FLEET_METHODS:
        raise argparse.ArgumentTypeError(
            f"unknown method {text!r}; choose from {','.join(FLEET_METHODS)}"
        )
    return method


def seed_value(text: str) -> int:
    """argparse type: a whole number >= 0."""
    return _whole_number(text, least=0)


def add_set_option(parser: argparse.ArgumentParser) -> None:
    """The repeatable ``--set KEY=VALUE`` option of ``reproduce`` and ``validate``."""
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        metavar="KEY=VALUE",
        help="set a field of every scenario, VALUE read as YAML; repeatable "
        "(e.g. --set agent.apf.rho0=1.0 --set training.max_episodes=200)",
    )


def add_out_option(
    parser: argparse.ArgumentParser, help_text: str, default: Path | None = None
) -> None:
    """The ``--out DIR`` option: the folder a command writes its results in."""
    parser.add_argument("--out", type=Path, default=default, metavar="DIR", help=help_text)


def add_format_option(parser: argparse.ArgumentParser, tables: str) -> None:
    """The ``--format`` option: ``parquet`` writes ``tables`` as Parquet too, beside the CSV."""
    from fleet.outputs.parquet import FORMATS, INSTALL

    help_text = (
        f"csv, or parquet: also {tables} as typed Parquet beside the CSV, once complete "
        f"(needs pyarrow: {INSTALL}; default: csv)"
    )
    parser.add_argument("--format", choices=FORMATS, default="csv", help=help_text)


def format_problems(args: argparse.Namespace, command: str) -> list[str]:
    """The line refusing ``--format parquet`` without pyarrow, before any work; else none (a
    command without ``--format`` has none)."""
    from fleet.outputs.parquet import parquet_problem

    problem = parquet_problem() if getattr(args, "format", "csv") == "parquet" else None
    return [f"{command}: {problem}"] if problem is not None else []


def report_problems(lines: Sequence[str]) -> int:
    """Print each problem on stderr; the exit status for them."""
    for line in lines:
        print(line, file=sys.stderr)
    return EXIT_PROBLEMS


def add_quiet_option(parser: argparse.ArgumentParser) -> None:
    """``-q``, ``--quiet``, ``--no-progress``: no progress (:mod:`fleet.cli.progress`)."""
    parser.add_argument(
        "-q",
        "--quiet",
        "--no-progress",
        dest="quiet",
        action="store_true",
        help="show no progress on stderr (no bar, no lines); results and problems still show",
    )


def out_problems(out: Path) -> list[str]:
    """The problem of an output folder that cannot be made or written in, found before any
    work; the folders made to find out are removed again."""
    if out.exists() and not out.is_dir():
        return [f"{out}: is a file, not a folder: choose another --out"]
    if (writer := holder(out)) is not None:
        return FolderBusy(out, writer).problems
    made = [folder for folder in (out, *out.parents) if not folder.exists()]  # deepest first
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=out):  # an existing folder may still refuse files
            pass
    except (OSError, ValueError) as err:  # ValueError: a NUL in the path
        verb = "write in" if out.is_dir() else "make"
        return [f"{out}: cannot {verb} the folder: {getattr(err, 'strerror', None) or err}"]
    finally:
        for folder in made:  # OSError: something else wrote there meanwhile
            with contextlib.suppress(OSError, ValueError):
                folder.rmdir()
    return []


def add_scenario_arguments(parser: argparse.ArgumentParser) -> None:
    """FILE, ``--scenario NAME`` and ``--set``: the commands that work on one scenario."""
    parser.add_argument("file", type=Path, metavar="FILE", help="scenario file (YAML)")
    parser.add_argument(
        "--scenario", metavar="NAME", help="the scenario to use, if FILE has several"
    )
    add_set_option(parser)


def load_one(
    file: Path, name: str | None, overrides: tuple[str, ...]
) -> tuple[Scenario | None, list[str]]:
    """The scenario :func:`fleet.scenario.loader.load_one_scenario` picks, or a list of problems."""
    from fleet.scenario.loader import ScenarioError, load_one_scenario

    if problems := override_problems(overrides):
        return None, problems
    try:
        return load_one_scenario(file, name, overrides), []
    except ScenarioError as err:
        return None, err.problems


def given_overrides(args: argparse.Namespace) -> tuple[str, ...]:
    """The ``--set`` options given, in order."""
    return tuple(args.overrides or ())


def override_problems(overrides: Sequence[str]) -> list[str]:
    """The problems of malformed ``--set`` options, checked once rather than per file."""
    from fleet.scenario.loader import ScenarioError, parse_overrides

    try:
        parse_overrides(overrides)
    except ScenarioError as err:
        return err.problems
    return []
