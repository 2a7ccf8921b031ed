"""``python -m benchmarks compiled-step``: the compiled step against the Python step, episodic,
lifelong and with route lengths in the infos."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from benchmarks import compiled_step
from benchmarks.fleet_step import Case, make_scenario
from fleet.env import FleetEnv


def test_a_case_with_a_horizon_is_a_lifelong_scenario() -> None:
    case = Case(10, 4, obstacles=20, horizon=70)
    env = FleetEnv(make_scenario(case, np.random.default_rng(0)))
    assert env.lifelong and env.max_cycles == 70
    assert not FleetEnv(make_scenario(Case(10, 4, obstacles=20), np.random.default_rng(0))).lifelong


def test_the_table_has_both_steps_of_every_case(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "compiled.json"
    assert compiled_step.main(["--quick", "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "command: python -m benchmarks compiled-step --quick --json" in printed
    payload = json.loads(out.read_text())
    cases = [(p["grid"], p["n"], p["mode"], p["route_info"]) for p in payload["pairs"]]
    assert cases == [
        ("10x10", 16, "episodic", False),
        ("64x64", 1024, "episodic", False),
        ("10x10", 16, "lifelong", False),
        ("64x64", 1024, "lifelong", False),
        ("10x10", 16, "episodic", True),
        ("64x64", 1024, "episodic", True),
    ]
    for pair in payload["pairs"]:
        assert pair["python"] > 0 and pair["compiled"] > 0
        assert pair["speedup"] == pytest.approx(pair["compiled"] / pair["python"])
        assert f"{pair['speedup']:.2f}x" in printed


def test_a_step_the_env_did_not_take_is_said(monkeypatch: pytest.MonkeyPatch) -> None:
    """A rate measured through the wrong step would be a wrong figure: it is refused."""
    monkeypatch.setattr("fleet.fleet_core.covers", lambda env: False)
    with pytest.raises(RuntimeError, match="did not take the step"):
        compiled_step.rate(Case(10, 4, obstacles=20), compiled_step.QUICK, 0, compiled=True)
