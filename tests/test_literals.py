"""Plain literals read without sympy (:mod:`linkc.literals`) give exactly the parser's value,
and everything else is left to the parser."""

from __future__ import annotations

import random

import pytest

from linkc.errors import LinkcError, Location
from linkc.expr import evaluate, parse_expression
from linkc.literals import literal_value


def parsed(text: str) -> float:
    return float(evaluate(parse_expression(text, Location()), {}, Location()))


def test_random_literals_match_the_parser_bit_for_bit() -> None:
    rng = random.Random(11)
    for _ in range(1000):
        kind = rng.random()
        if kind < 0.3:
            number = str(rng.randint(0, 1000))
        elif kind < 0.6:
            number = f"{rng.uniform(0, 500):.{rng.randint(0, 9)}f}"
        else:
            number = f"{rng.uniform(0, 1e6):.{rng.randint(1, 15)}e}"
        for text in (number, "-" + number, "+" + number, number + "deg", "-" + number + "deg",
                     number + "rad"):
            assert literal_value(text) == parsed(text), text


@pytest.mark.parametrize("text", ["0.5", "5.", ".5", "30deg", "360deg", "-90deg", "+1.5rad",
                                  "1e300", "2.5e-3", "-0", "-0.0deg", " 45deg ", "0123"])
def test_edge_literals_match_the_parser(text) -> None:
    value = literal_value(text)
    assert value is not None
    want = parsed(text)
    assert value == want and str(value) == str(want)  # the same bits, also for zero


@pytest.mark.parametrize("text", ["1e301", "pi", "2*pi", "30 deg", "- 5", "l1", "1e", "",
                                  "--1", "5deg2", "0x10", "1_000", "１２", "1" * 41])
def test_other_text_is_left_to_the_parser(text) -> None:
    assert literal_value(text) is None
    try:  # whatever the parser says (a value or a located error), it is not ours
        parsed(text)
    except LinkcError:
        pass
