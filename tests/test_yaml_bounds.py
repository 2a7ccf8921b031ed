"""Every YAML document is bounded before anything walks it: alias bombs ("billion laughs"),
cyclic aliases and huge integers give one clean line, fast and in little memory, on every path
(a scenario file, a sweep file and its base, ``--set``); documents within the bounds load as
PyYAML loads them."""

from __future__ import annotations

import itertools
import time
import tracemalloc
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from fleet.cli.commands import main
from fleet.experiments.sweep_spec import is_sweep_file, load_sweep
from fleet.scenario import yaml_text
from fleet.scenario.loader import ScenarioError, load_scenarios, parse_overrides

PAPER = Path(__file__).resolve().parents[1] / "scenarios" / "paper.yaml"

LIMIT = f"too large: more than {yaml_text.MAX_NODES} values with every alias expanded"
CYCLE = "an alias inside its own anchor (a cycle)"
HUGE = f"an integer of 5000 digits (at most {yaml_text.MAX_INT_DIGITS} are read)"


def laughs(levels: int) -> list[str]:
    """Anchored flow lists ``&a [1, ...]``, ``&b [*a, ...]``, ...: nine aliases of the list
    before in each, so level ``n`` expands to 9**n items; the 7th (``g``) passes the budget."""
    names = "abcdefghi"[:levels]
    first = f"&a [{', '.join(['1'] * 9)}]"
    return [first] + [f"&{n} [{', '.join([f'*{p}'] * 9)}]" for p, n in itertools.pairwise(names)]


def bomb(indent: int) -> str:
    """A billion laughs (9**9 items) as the lines ``a: &a [...]`` to ``i: &i [...]`` at
    ``indent``: the level past the budget, ``g``, is on the 7th line."""
    pad = " " * indent
    return "".join(f"{pad}{n}: {value}\n" for n, value in zip("abcdefghi", laughs(9), strict=True))


SCENARIO = """\
name: c
grid: {size: 3, ascii: "...\\n###\\n###"}
robots:
  - start: [0, 0]
    destination: [2, 0]
stations: [{position: [1, 0]}]
"""

# Where a bomb goes: (file text, the problem's line number, its field path).
PLACES: dict[str, tuple[str, int, str]] = {
    "robot agent extras": (
        SCENARIO.replace("[2, 0]\n", "[2, 0]\n    agent:\n      notes:\n" + bomb(8)),
        14,
        "robots[0].agent.notes.g",
    ),
    "top-level x- key": ("x-laughs:\n" + bomb(2) + SCENARIO, 8, "x-laughs.g"),
    "sweep set value": (
        "base: base.yaml\nset:\n  agent.notes:\n" + bomb(4) + "grid: {policy: [fis]}\n",
        10,
        "set.agent.notes.g",
    ),
    "sweep grid value": (
        "base: base.yaml\ngrid:\n  policy: [fis]\n  agent.notes:\n    - " + bomb(6)[6:],
        11,
        "grid.agent.notes[0].g",
    ),
    "inline sweep scenario": (
        "scenario:\n  name: c\n  notes:\n" + bomb(4) + "grid: {policy: [fis]}\n",
        10,
        "scenario.notes.g",
    ),
}


@contextmanager
def bounded(seconds: float = 2.0, megabytes: float = 50.0) -> Iterator[None]:
    """Assert the block runs within ``seconds`` and allocates at most ``megabytes`` at its peak."""
    tracemalloc.start()
    start = time.perf_counter()
    try:
        yield
    finally:
        elapsed = time.perf_counter() - start
        peak = tracemalloc.get_traced_memory()[1] / 1e6
        tracemalloc.stop()
    assert elapsed < seconds, f"took {elapsed:.2f} s"
    assert peak < megabytes, f"peaked at {peak:.1f} MB"


def problems(load: Callable[[Path], Any], path: Path) -> list[str]:
    """The problem lines ``load`` gives for ``path``, within the time and memory bounds."""
    with bounded(), pytest.raises(ScenarioError) as caught:
        load(path)
    assert str(caught.value) == "\n".join(caught.value.problems)
    return caught.value.problems


def validate(capsys: pytest.CaptureFixture[str], *argv: str) -> list[str]:
    """The stderr lines of ``fleet validate ARGV``, which must fail (exit 2) within bounds."""
    capsys.readouterr()
    with bounded():
        assert main(["validate", *argv]) == 2
    return capsys.readouterr().err.splitlines()


@pytest.mark.parametrize(("text", "line", "loc"), PLACES.values(), ids=PLACES.keys())
def test_a_bomb_anywhere_is_one_line_in_every_loader(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, line: int, loc: str
) -> None:
    (tmp_path / "base.yaml").write_text(SCENARIO, encoding="utf-8")
    path = tmp_path / "bomb.yaml"
    path.write_text(text, encoding="utf-8")
    expected = [f"{path}:{line}: {loc}: {LIMIT}"]
    assert not is_sweep_file(path)  # it does not parse as a sweep: the scenario loader runs
    assert problems(load_scenarios, path) == expected
    assert problems(load_sweep, path) == expected
    assert validate(capsys, str(path)) == expected


def test_a_bomb_in_a_sweeps_base_file_names_that_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    base = tmp_path / "base.yaml"
    base.write_text(PLACES["top-level x- key"][0], encoding="utf-8")
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text("base: base.yaml\ngrid: {policy: [fis]}\n", encoding="utf-8")
    assert is_sweep_file(sweep)
    expected = [f"{base}:8: x-laughs.g: {LIMIT}"]
    assert problems(load_sweep, sweep) == expected
    assert validate(capsys, str(sweep)) == expected


def test_one_long_string_aliased_a_million_times_is_refused(tmp_path: Path) -> None:
    text = "x-s: &s " + "y" * 1000 + "\n"  # 10_000 aliases of 1000 characters: 10**7
    text += "x-l: &l [" + ", ".join(["*s"] * 100) + "]\n"
    text += "x-m: [" + ", ".join(["*l"] * 101) + "]\n" + SCENARIO
    path = tmp_path / "long.yaml"
    path.write_text(text, encoding="utf-8")
    limit = f"too large: more than {yaml_text.MAX_CHARS} characters with every alias expanded"
    assert problems(load_scenarios, path) == [f"{path}:3: x-m: {limit}"]


CYCLES = {
    "list": ("x-loop: &l [1, *l]\n" + SCENARIO, "FILE:1: x-loop: " + CYCLE),
    "merge key": ("x-m: &m {a: 1, <<: *m}\n" + SCENARIO, "FILE:1: x-m: " + CYCLE),
    "deep": (SCENARIO + "x-d: {a: &d [{b: [*d]}]}\n", "FILE:7: x-d.a: " + CYCLE),
    "the document": ("&doc {name: c, x-self: *doc}\n", "FILE:1: " + CYCLE),
}


@pytest.mark.parametrize(("text", "expected"), CYCLES.values(), ids=CYCLES.keys())
def test_a_cyclic_alias_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, expected: str
) -> None:
    path = tmp_path / "cycle.yaml"
    path.write_text(text, encoding="utf-8")
    lines = [expected.replace("FILE", str(path))]
    assert problems(load_scenarios, path) == lines
    assert validate(capsys, str(path)) == lines


def test_a_huge_integer_is_refused_at_its_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "big.yaml"
    path.write_text(SCENARIO + "seeds: [1, " + "9" * 5000 + "]\n", encoding="utf-8")
    expected = [f"{path}:7: seeds[1]: {HUGE}"]
    assert problems(load_scenarios, path) == expected
    assert validate(capsys, str(path)) == expected
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(
        "base: big.yaml\nset:\n  seed: " + "9" * 5000 + "\ngrid: {policy: [fis]}\n",
        encoding="utf-8",
    )
    assert problems(load_sweep, sweep) == [f"{sweep}:3: set.seed: {HUGE}"]


def test_a_huge_integer_through_set_is_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    text = "training.max_episodes=" + "9" * 5000
    lines = validate(capsys, str(PAPER), "--set", text)
    assert lines == [f"--set {text[:57]}...: VALUE: {HUGE}"]  # the text cut short


def test_set_values_are_bounded_too() -> None:
    texts = ["a.b=[" + ", ".join(laughs(8)) + "]", "c=&c [*c]", "d=[1, 2]"]
    with bounded(), pytest.raises(ScenarioError) as caught:
        parse_overrides(texts)
    assert caught.value.problems == [
        f"--set {texts[0][:57]}...: VALUE[6]: {LIMIT}",
        f"--set c=&c [*c]: VALUE: {CYCLE}",
    ]


@pytest.mark.parametrize(
    ("text", "digits"),
    [
        ("9" * 31, 31),
        ("-" + "1_0" * 16, 32),
        ("0x" + "f" * 31, 31),
        ("!!int '" + "1" * 31 + "'", 31),
    ],
)
def test_every_form_of_a_long_integer_is_counted(text: str, digits: int) -> None:
    with pytest.raises(yaml_text.BoundError) as caught:
        yaml_text.load(f"a:\n  b: {text}\n")
    assert caught.value.problem == f"an integer of {digits} digits (at most 30 are read)"
    assert caught.value.loc == ("a", "b")
    assert caught.value.problem_mark is not None and caught.value.problem_mark.line == 1


def test_what_is_within_the_bounds_reads_as_before() -> None:
    assert yaml_text.load("x: " + "9" * 30) == {"x": int("9" * 30)}
    assert yaml_text.load("x: 1e999") == {"x": float("inf")}  # the schema refuses it
    assert yaml_text.load("x: '" + "9" * 5000 + "'") == {"x": "9" * 5000}  # text, not a number
    assert yaml_text.load("") is None
    deep = "- " * 300 + "1"
    assert yaml_text.load(deep) == yaml.load(deep, Loader=yaml_text.NumbersLoader)


def test_loading_leaves_merge_keys_in_the_tree() -> None:
    text = "a: &a {x: 1, y: 2}\nb:\n  <<: *a\n  x: 3\n"
    data, root = yaml_text.read(text)
    assert data == {"a": {"x": 1, "y": 2}, "b": {"x": 3, "y": 2}}
    assert yaml.serialize(root) == yaml.serialize(yaml.compose(text))


def test_a_real_file_is_far_within_the_bounds() -> None:
    root = yaml_text.read(PAPER.read_text(encoding="utf-8")).root
    assert root is not None
    size = yaml_text.expanded_size(root)
    assert 1000 < size.values < yaml_text.MAX_NODES // 100
    assert size.chars < yaml_text.MAX_CHARS // 1000


# Random documents: keys ``k0, k1, ...``, each anchored (``&n0``), whose values are flow
# collections of scalars and aliases of earlier keys, so an alias may appear many times over.
SCALARS = st.sampled_from(["1", "-2", "0.5", "1e3", "x", "'q'", "true", "~", "0x1f", "''"])


def values(anchors: int) -> st.SearchStrategy[str]:
    """A flow value: a scalar, an alias of one of ``anchors`` earlier anchors, or a collection."""
    leaves = SCALARS | st.integers(0, anchors - 1).map(lambda i: f"*n{i}") if anchors else SCALARS
    return st.recursive(
        leaves,
        lambda inner: (
            st.lists(inner, max_size=4).map(lambda items: f"[{', '.join(items)}]")
            | st.dictionaries(st.sampled_from("abcde"), inner, max_size=3).map(
                lambda pairs: "{" + ", ".join(f"{k}: {v}" for k, v in pairs.items()) + "}"
            )
        ),
        max_leaves=6,
    )


@st.composite
def documents(draw: st.DrawFn) -> str:
    lines = []
    for i in range(draw(st.integers(1, 5))):
        value = draw(values(i))
        lines.append(f"k{i}: &n{i} {f'[{value}]' if value.startswith('*') else value}\n")
    return "".join(lines)


def expanded(data: Any) -> int:
    """How many values ``data`` holds, each shared object counted where it appears."""
    if isinstance(data, dict):
        return 1 + sum(expanded(key) + expanded(value) for key, value in data.items())
    if isinstance(data, list):
        return 1 + sum(expanded(item) for item in data)
    return 1


@settings(max_examples=200, deadline=None)
@given(documents(), st.integers(1, 60))
def test_the_bound_counts_the_expanded_data(text: str, budget: int) -> None:
    plain = yaml.load(text, Loader=yaml_text.NumbersLoader)
    root = yaml_text.read(text).root
    assert root is not None
    assert yaml_text.expanded_size(root).values == expanded(plain)
    assert yaml_text.load(text) == plain
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(yaml_text, "MAX_NODES", budget)
        if expanded(plain) > budget:
            with pytest.raises(yaml_text.BoundError, match="too large"):
                yaml_text.load(text)
        else:
            assert yaml_text.load(text) == plain
