"""Our YAML reading: the safe loader's, with exponents read as numbers as YAML 1.2 reads them."""

from __future__ import annotations

import math

import pytest
import yaml

from fleet.scenario import yaml_text


@pytest.mark.parametrize(
    ("text", "number"),
    [
        ("1e-3", 0.001),
        ("-2E5", -200000.0),
        ("1.5e3", 1500.0),
        ("+.5e1", 5.0),
        ("1.e2", 100.0),
        ("1_000e2", 100000.0),
        ("1.5e+3", 1500.0),  # YAML 1.1's own form still
    ],
)
def test_exponents_are_numbers(text: str, number: float) -> None:
    assert yaml.safe_load(f"x: {text}")["x"] in (text, number)  # PyYAML alone: text or number
    assert yaml_text.load(f"x: {text}") == {"x": number}


@pytest.mark.parametrize("text", ["1e", "e5", "._e3", ".e3", "3e1.5", "1e3x", "'1e3'", "0x1e3"])
def test_what_is_not_a_number_stays_what_it_was(text: str) -> None:
    assert yaml_text.load(f"x: {text}") == yaml.safe_load(f"x: {text}")


def test_everything_else_is_the_safe_loaders() -> None:
    text = "a: 10\nb: .inf\nc: yes\nd: [1, 2.5]\ne: ~\nf: name\n"
    assert yaml_text.load(text) == yaml.safe_load(text)
    assert math.isinf(yaml_text.load("x: -.inf")["x"])
    with pytest.raises(yaml.constructor.ConstructorError):
        yaml_text.load("x: !!python/object/apply:os.system [ls]")


def test_the_node_tree_reads_the_same_numbers() -> None:
    root = yaml_text.read("x: 1e-3\n").root
    assert root is not None
    assert root.value[0][1].tag == "tag:yaml.org,2002:float"
