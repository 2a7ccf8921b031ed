"""The plain-PettingZoo-loop example of docs/training.md runs, and learns the long trip."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

DOC = Path(__file__).resolve().parents[1] / "docs" / "training.md"


def _python_blocks(text: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", text, re.DOTALL)


@pytest.mark.slow
def test_the_plain_loop_example_beats_random(monkeypatch: pytest.MonkeyPatch, capsys):
    monkeypatch.chdir(DOC.parents[1])  # the example names its scenario from the repository
    (block,) = _python_blocks(DOC.read_text())
    namespace: dict = {}
    exec(compile(block, str(DOC), "exec"), namespace)
    ours, coin = namespace["ours"], namespace["coin"]
    assert ours.mean["completion_rate"] > coin.mean["completion_rate"]
    assert "completion: binned Q 1.00, random 0.00" in capsys.readouterr().out
