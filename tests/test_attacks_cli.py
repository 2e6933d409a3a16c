"""Hostile model files through `linkc check`: each is a located error and nothing runs.

The subprocess timeout only guards against hangs; it is not a timing assertion.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

HANG_GUARD_SECONDS = 60


def linkc(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "linkc", *args], cwd=cwd, capture_output=True,
                          text=True, timeout=HANG_GUARD_SECONDS)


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
def test_attack_is_a_located_error(name: str, tmp_path: Path) -> None:
    path = tmp_path / "attack.yaml"
    path.write_text(ATTACKS[name], encoding="utf-8")
    result = linkc("check", str(path), cwd=tmp_path)
    assert result.returncode == 1, (result.stdout, result.stderr[:500])
    first = result.stderr.splitlines()[0]
    match = LOCATED.match(first)
    assert match and match["file"] == str(path) and int(match["line"]) >= 1, first[:300]
    assert "Traceback" not in result.stderr
    assert result.stdout.endswith("1 file checked, 1 with errors\n")
    assert not (tmp_path / "SENTINEL").exists()


def test_expression_errors_point_into_the_line(tmp_path: Path) -> None:
    path = tmp_path / "attack.yaml"
    path.write_text(ATTACKS["import"], encoding="utf-8")
    first = linkc("check", str(path), cwd=tmp_path).stderr.splitlines()[0]
    match = LOCATED.match(first)
    assert match and int(match["line"]) == 4 and int(match["col"]) >= 7


def test_help_does_not_import_heavy_libraries(tmp_path: Path) -> None:
    code = (
        "import sys\n"
        "from linkc.cli import app\n"
        "try:\n"
        "    app(['--help'], standalone_mode=False)\n"
        "except SystemExit:\n"
        "    pass\n"
        "heavy = sorted(m for m in ('sympy', 'scipy', 'numpy', 'trimesh', 'pydantic')"
        " if m in sys.modules)\n"
        "print('HEAVY=' + ','.join(heavy))\n"
    )
    result = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                            text=True, timeout=HANG_GUARD_SECONDS)
    assert result.returncode == 0, result.stderr
    assert result.stdout.splitlines()[-1] == "HEAVY="
    assert "check" in result.stdout and "schema" in result.stdout
