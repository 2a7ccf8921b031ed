"""The package's conventions: a version, a licence, type hints marked, PettingZoo's env names,
a typed ``parallel_env``, help for every option, sweeps that say no before they start and
leave no lock behind, and a run's closing line that tells the time it took."""

from __future__ import annotations

import argparse
import inspect
import subprocess
import sys
import tomllib
import types
from importlib import metadata
from pathlib import Path

import pytest
from pettingzoo.test import api_test
from pettingzoo.utils.conversions import parallel_to_aec_wrapper
from pettingzoo.utils.wrappers import OrderEnforcingWrapper

import fleet
from fleet.cli.commands import build_parser, main
from fleet.env import FleetEnv, env, parallel_env, raw_env
from fleet.experiments.fleet_runs import FLEET_METHODS
from fleet.outputs import LOCK

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ROOT / "scenarios" / "sweeps" / "scheduling_smoke.yaml"


def test_the_version_is_the_installed_distributions() -> None:
    assert fleet.__version__ == metadata.version("arp-fleet")
    done = subprocess.run(
        [sys.executable, "-m", "fleet", "--version"], capture_output=True, text=True
    )
    assert done.returncode == 0 and done.stdout.strip() == f"fleet {fleet.__version__}"


def test_the_licence_matches_pyproject() -> None:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["license"] == {"text": "MIT"}
    assert (ROOT / "LICENSE").read_text().startswith("MIT License")


def test_every_package_says_it_is_typed() -> None:
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    for package in ("arp_agent", "stations", "fleet"):
        assert (ROOT / package / "py.typed").is_file()
        assert "py.typed" in data["package-data"][package]


def test_parallel_env_names_its_arguments() -> None:
    parameters = inspect.signature(parallel_env).parameters
    assert list(parameters) == ["scenario", "max_cycles", "render_mode", "route_info", "agents"]
    assert all(p.kind is p.POSITIONAL_OR_KEYWORD for p in parameters.values())
    made = parallel_env(max_cycles=7, render_mode="ansi")
    assert isinstance(made, FleetEnv) and made.max_cycles == 7 and made.render_mode == "ansi"


def test_raw_env_is_the_aec_form_unwrapped() -> None:
    raw = raw_env(max_cycles=20)
    assert isinstance(raw, parallel_to_aec_wrapper)
    assert isinstance(env(max_cycles=20), OrderEnforcingWrapper)
    api_test(raw, num_cycles=10)


def test_every_option_has_help_and_the_methods_are_listed() -> None:
    parser = build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name, command in commands.choices.items():
        for action in command._actions:
            if not isinstance(action, argparse._HelpAction):
                text = action.help or ""
                assert text.strip() and not text.startswith("(default"), (name, action.dest)
    run_help = subprocess.run(
        [sys.executable, "-m", "fleet", "run", "--help"], capture_output=True, text=True
    ).stdout
    assert all(method in " ".join(run_help.split()) for method in FLEET_METHODS)


def test_a_sweep_refuses_a_used_folder_before_it_starts_and_leaves_no_lock(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    argv = ["sweep", str(SMOKE), "--out", str(out), "--workers", "1", "--no-figures"]
    assert main(argv) == 0
    assert not (out / LOCK).exists()
    capsys.readouterr()
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        f"{out / 'results.csv'}: exists: pass --resume to go on with it, or choose another --out"
    ]
    assert main([*argv, "--resume"]) == 0 and not (out / LOCK).exists()


def test_a_runs_closing_line_tells_the_whole_commands_time(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    clock = iter([100.0, 111.25])  # the command's start, then its end
    fake = types.SimpleNamespace(perf_counter=lambda: next(clock))  # (the command's clock only)
    monkeypatch.setattr("fleet.cli.commands.time", fake)
    scenario = ROOT / "scenarios" / "fleet_one_charger.yaml"
    assert main(["run", str(scenario), "--method", "threshold", "--out", str(tmp_path)]) == 0
    assert capsys.readouterr().out.rstrip().endswith(f"results in {tmp_path} (11.2 s)")
