"""Attack corpus against the library: hostile expressions and YAML documents.

Each input must raise linkc's own error (located) after a bounded amount of work, and a
sentinel file proves that nothing was executed. The bound is a step counter, not a clock:
the number of function calls (Python and C, counted with ``sys.setprofile``) while the input
is read, the same on every machine. (A single C call that never returned, say an evaluated
power tower, would not be counted: it would hang the test rather than fail it.)
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from linkc.errors import ExpressionError, LinkcError, SourceError
from linkc.expr import parse_equation, parse_expression
from linkc.source import load_source, load_text

#: function calls allowed for reading one hostile input; the costliest, the alias bomb (9^12
#: nodes if expanded), is refused after about 0.45 million
STEP_BUDGET = 5_000_000


class StepBudgetExceeded(BaseException):
    """Raised inside the code under test when it exceeds :data:`STEP_BUDGET` (a
    BaseException, so that no ``except Exception`` in linkc can swallow it)."""


@contextlib.contextmanager
def step_counter(budget: int = STEP_BUDGET) -> Iterator[list[int]]:
    """Count function calls inside the block (``[count]``); raise StepBudgetExceeded
    when they exceed ``budget``."""
    count = [0]

    def profile(frame, event, arg) -> None:
        if event in ("call", "c_call"):
            count[0] += 1
            if count[0] > budget:
                raise StepBudgetExceeded(f"more than {budget} function calls")

    if sys.getprofile() is not None:  # a profiler (cProfile) owns the hook: do not break it
        pytest.skip("another profiler is installed (sys.setprofile): steps cannot be counted")
    sys.setprofile(profile)
    try:
        yield count
    finally:
        sys.setprofile(None)


def command(sentinel: Path) -> str:
    return f"touch {sentinel}"


def expression_attacks(sentinel: Path) -> dict[str, str]:
    cmd = command(sentinel)
    return {
        "import": f"__import__('os').system('{cmd}')",
        "class": "().__class__",
        "class_bases": "().__class__.__bases__[0].__subclasses__()",
        "lambda": "lambda: 0",
        "attribute": "x.__class__",
        "dunder_name": "__builtins__",
        "inner_dunder": "a__b + 1",
        "eval": f"eval('{cmd}')",
        "exec_call": "exec(1)",
        "sympify_style": "Symbol('x')",
        "power_tower": "9^9^9^9",
        "power_tower_stars": "9**9**9**9",
        "big_power": "10^(10^10)",
        "deep_parentheses": "(" * 10_000 + "x" + ")" * 10_000,
        "deep_within_length": "(" * 900 + "x" + ")" * 900,
        "deep_calls": "sin(" * 300 + "x" + ")" * 300,
        "megabyte": "x+" * (512 * 1024) + "x",
        "long_number": "9" * 100_000,
        "huge_literal_exponent": "1e999999999",
        "format_string": "'{0.__class__}'.format(1)",
        "semicolon": "x; import os",
        "newline_statement": "x\nimport os",
    }


def yaml_attacks(sentinel: Path) -> dict[str, str]:
    cmd = command(sentinel)
    bomb = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for level in range(1, 12):
        refs = ", ".join([f"*a{level - 1}"] * 9)
        bomb.append(f"a{level}: &a{level} [{refs}]")
    return {
        "apply_system": f'linkc: 1\nx: !!python/object/apply:os.system ["{cmd}"]\n',
        "apply_system_flow": f'{{linkc: 1, x: !!python/object/apply:os.system ["{cmd}"]}}\n',
        "object_new": f'x: !!python/object/new:os.system ["{cmd}"]\n',
        "subprocess": f"x: !!python/object/apply:subprocess.check_output [[sh, -c, '{cmd}']]\n",
        "python_name": "x: !!python/name:os.system\n",
        "python_module": "x: !!python/module:os\n",
        "tag_on_key": f'? !!python/object/apply:os.system ["{cmd}"]\n: 1\n',
        "tag_directive": (
            f"%TAG !p! tag:yaml.org,2002:python/\n---\nx: !p!object/apply:os.system ['{cmd}']\n"
        ),
        "alias_bomb": "\n".join(bomb) + "\n",
        "deep_flow": "x: " + "[" * 100_000 + "]" * 100_000 + "\n",
        "deep_block": "".join("  " * i + f"k{i}:\n" for i in range(200)),
    }


def bounded(call: Callable[[], object]) -> tuple[LinkcError, int]:
    """The LinkcError ``call`` raises and the function calls it took."""
    with pytest.raises(LinkcError) as info, step_counter() as steps:
        call()
    return info.value, steps[0]


@pytest.mark.parametrize("name", sorted(expression_attacks(Path("s"))))
def test_expression_attack(name: str, tmp_path: Path) -> None:
    sentinel = tmp_path / "SENTINEL"
    text = expression_attacks(sentinel)[name]
    error, steps = bounded(lambda: parse_expression(text))
    assert isinstance(error, ExpressionError)
    assert error.location.line == 1 and error.location.column >= 1
    assert steps < STEP_BUDGET
    error, steps = bounded(lambda: parse_equation(f"y = {text}"))
    assert isinstance(error, ExpressionError)
    assert steps < STEP_BUDGET
    assert not sentinel.exists()


@pytest.mark.parametrize("name", sorted(yaml_attacks(Path("s"))))
def test_yaml_attack(name: str, tmp_path: Path) -> None:
    sentinel = tmp_path / "SENTINEL"
    text = yaml_attacks(sentinel)[name]
    error, steps = bounded(lambda: load_text(text, "attack.yaml"))
    assert isinstance(error, SourceError)
    assert error.location.file == "attack.yaml"
    assert error.location.line >= 1 and error.location.column >= 1
    assert steps < STEP_BUDGET
    path = tmp_path / "attack.yaml"
    path.write_text(text)
    error, steps = bounded(lambda: load_source(path))
    assert isinstance(error, SourceError)
    assert steps < STEP_BUDGET
    assert not sentinel.exists()


def test_python_tag_is_located_at_the_tag(tmp_path: Path) -> None:
    sentinel = tmp_path / "SENTINEL"
    error, _ = bounded(lambda: load_text(yaml_attacks(sentinel)["apply_system"], "m.yaml"))
    assert (error.location.line, error.location.column) == (2, 4)
    assert "!!python/object/apply:os.system" in error.message
    assert not sentinel.exists()


def test_expression_attacks_are_located_in_the_file(tmp_path: Path) -> None:
    doc = load_text("parameters:\n  l1: \"1 + __import__('os')\"\n", "m.yaml")
    location = doc.locate(("parameters", "l1"))
    with pytest.raises(ExpressionError) as info:
        parse_expression(doc.data["parameters"]["l1"], location)
    assert str(info.value.location) == "m.yaml:2:12"
    assert info.value.message == "names may not contain '__' (in '__import__')"
