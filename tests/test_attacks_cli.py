"""Hostile model files through `linkc check`: each is a located error and nothing runs.

The command runs in-process in the test's own folder, where the attacks would write their
sentinel file.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from conftest import run_cli


def linkc(*args: str, cwd: Path, monkeypatch: pytest.MonkeyPatch):
    monkeypatch.chdir(cwd)
    return run_cli(list(args))


def model_with(expression: str) -> str:
    return ("linkc: 1\nname: Attack\nparameters:\n"
            f"  a: {expression}\n"
            "pairs: [{type: rotational, variables: [q], lower: Workbench, upper: b}]\n")


def quoted(text: str) -> str:
    return "'" + text.replace("'", "''") + "'"


def _bomb() -> str:
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for i in range(1, 10):
        prev = f"*a{i - 1}"
        lines.append(f"a{i}: &a{i} [{', '.join([prev] * 9)}]")
    return "linkc: 1\nname: Bomb\n" + "\n".join(lines) + "\n"


ATTACKS = {
    "import": model_with(quoted("__import__('os').system('touch SENTINEL')")),
    "class": model_with(quoted("().__class__")),
    "lambda": model_with(quoted("lambda: 0")),
    "dunder_expr": model_with(quoted("__builtins__")),
    "dunder_name": "linkc: 1\nname: Attack\nparameters:\n  __class__: 1\n",
    "power_tower": model_with(quoted("9^9^9^9")),
    "deep_parens": model_with(quoted("(" * 10_000 + "1" + ")" * 10_000)),
    "nested_parens": model_with(quoted("(" * 900 + "1" + ")" * 900)),
    "huge_expression": model_with(quoted("1+" * (512 * 1024) + "1")),
    "python_tag": "linkc: 1\nname: Attack\nparameters:\n"
                  "  a: !!python/object/apply:os.system ['touch SENTINEL']\n",
    "alias_bomb": _bomb(),
}
LOCATED = re.compile(r"^(?P<file>.+?):(?P<line>\d+):(?P<col>\d+): error: \S")


@pytest.mark.parametrize("name", sorted(ATTACKS))
def test_attack_is_a_located_error(name: str, tmp_path: Path, monkeypatch) -> None:
    path = tmp_path / "attack.yaml"
    path.write_text(ATTACKS[name], encoding="utf-8")
    result = linkc("check", str(path), cwd=tmp_path, monkeypatch=monkeypatch)
    assert result.exit_code == 1, (result.stdout, result.stderr[:500])
    first = result.stderr.splitlines()[0]
    match = LOCATED.match(first)
    assert match and match["file"] == str(path) and int(match["line"]) >= 1, first[:300]
    assert "Traceback" not in result.stderr
    assert result.stdout.endswith("1 file checked, 1 with errors\n")
    assert not (tmp_path / "SENTINEL").exists()


def test_expression_errors_point_into_the_line(tmp_path: Path, monkeypatch) -> None:
    path = tmp_path / "attack.yaml"
    path.write_text(ATTACKS["import"], encoding="utf-8")
    first = linkc("check", str(path), cwd=tmp_path, monkeypatch=monkeypatch).stderr.splitlines()[0]
    match = LOCATED.match(first)
    assert match and int(match["line"]) == 4 and int(match["col"]) >= 7

