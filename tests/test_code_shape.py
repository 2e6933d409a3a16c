"""Code shape rules of the project: short functions, small command modules."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "linkc"
MAX_FUNCTION = 80  # lines of a function body, counted from its first statement
MAX_CLI_MODULE = 300


def _long_functions() -> list[str]:
    out = []
    for path in sorted(PACKAGE.rglob("*.py")):
        tree = ast.parse(path.read_text(), str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                first = node.body[0]  # the docstring counts, the signature does not
                length = node.end_lineno - first.lineno + 1
                if length > MAX_FUNCTION:
                    rel = path.relative_to(PACKAGE.parent)
                    out.append(f"{rel}:{node.lineno}: {node.name} has {length} lines")
    return out


def test_no_function_body_over_80_lines() -> None:
    long = _long_functions()
    assert not long, "functions over 80 lines:\n" + "\n".join(long)


def test_cli_modules_are_small() -> None:
    big = [f"{p.name}: {n} lines" for p in sorted((PACKAGE / "cli").glob("*.py"))
           if (n := len(p.read_text().splitlines())) >= MAX_CLI_MODULE]
    assert not big, "cli modules of 300 lines or more:\n" + "\n".join(big)
