"""A seeded fuzzer of model files and command lines (issue 15), shared by the test suite
(``tests/test_fuzz_cli.py``, a few hundred cases) and the long run (``make fuzz``).

Cases are mutations of the bundled models and of fresh ones: leaf values replaced by hostile
ones (overflowing, undefined, complex, non-ASCII digits, control characters, huge, deep),
keys deleted or added, list items duplicated, subtrees swapped, and text-level damage
(inserted characters, truncation, duplicated lines). Everything is drawn from one
``random.Random(seed)``, so a failing case is reproduced by its seed and index.
"""

from __future__ import annotations

import copy
import json
import random
import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

ROOT = Path(__file__).resolve().parent.parent
MODELS = ROOT / "models"

#: a fresh model that is in no file of the repository: a slider-crank in another frame
FRESH = """linkc: 1
name: Press
workbench: bed
parameters: {arm: 3, rod: 8, lift: 1.5}
derived: {reach: arm + rod, half: arm/2}
pairs:
  - {type: rotational, variables: [w], lower: bed, upper: arm_link}
  - {type: rotational, variables: [u], lower: {link: arm_link, marker: {translate: [arm, 0, 0]}},
     upper: rod_link}
  - {type: translational, variables: [s], lower: {link: bed, marker: {rotate: {axis: y,
     angle: 90deg}, translate: [0, lift, 0]}}, upper: ram}
  - {type: rotational, variables: [v], lower: {link: rod_link, marker: {translate: [rod, 0, 0]}},
     upper: ram}
drive: {w: 30deg, u: -0.5, s: 9}
geometry:
  arm_link: [{link_shape: {length: arm, r1: 0.3, r2: 0.3, width: 0.1}}]
  ram: [{box: {size: [1, 1, 1]}, color: steelblue}]
motions:
  stroke: {keyframes: [{w: 0deg}, {w: 90deg}], resolution: 4}
expect: {mobility: 1}
"""

HOSTILE: list[Any] = [
    "exp(1000)", "1/0", "0/0", "sqrt(-1)", "log(0)", "acos(2)", "10^300*10^300", "tan(pi/2)",
    "atan2(0, 0)", "1e300*1e300", "(1e300)^2", "sin(10^40)", "acos(cos(1e300 - 1e-300 + 795))",
    "9" * 50, int("9" * 60), int("7" * 4000), 10**40, 2**63, -(2**63), 1e308, -1e308, 1e-320,
    float("nan"), float("inf"), -float("inf"), 0, -0.0, 1, -1, 0.5, 123456789.0,
    "\u09ea", "\u0661\u066b\u0665", "\uff18", "x\n::error file=a::INJ", "\x1b[2J", "\u202eab",
    "\u2028", "", " ", "(" * 49 + "1" + ")" * 49, "a" * 300, "__import__('os')", "1 +",
    "max(1,2,3,4,5,6,7,8,9)", "min(arm, rod)", "30deg", "pi/2", "-pi", "1e999", "q1",
    True, False, None, [], {}, [1, 2, 3], [0, 0, 0], {"a": 1}, {"translate": [1, 2]},
    "rotational", "fixed", "spherical", "Workbench", "Ground", "../outside.stl", "x.stl",
    "arm*arm*arm*arm", "reach/(arm - arm)", "sqrt(arm - 100)", "exp(exp(exp(10)))",
]
KEYS = ["linkc", "name", "units", "length", "ground", "workbench", "placement", "parameters",
        "derived", "implicit", "variables", "equations", "freeze", "pairs", "type", "lower",
        "upper", "link", "marker", "translate", "rotate", "axis", "angle", "matrix", "in_place",
        "dh", "limits", "pose", "loop_variables", "locking", "enforce_dof", "drive", "rates",
        "geometry", "mesh", "motions", "keyframes", "resolution", "cycle_time", "trace",
        "attach", "model", "as", "common", "expect", "mobility", "loops", "x\u202e", "bad key"]
TEXT_DAMAGE = ["\x00", "\t", ":", "{", "}", "[", "- ", "&a ", "*a", "!!python/name:os.system ",
               "!<tag:x%0A> ", "\ufeff", "'", '"', "\\", "%TAG ! x\n", "---\n", "\n  ", "#",
               "\x1b", "\u202e", "? ", "<<: *a\n"]


def seed_texts() -> dict[str, str]:
    """Name -> model text: every bundled model and the fresh one."""
    texts = {p.name: p.read_text(encoding="utf-8") for p in sorted(MODELS.glob("*.yaml"))}
    texts["press.yaml"] = FRESH
    return texts


def prepare(folder: Path) -> None:
    """Copy what seed models refer to (meshes, attached models) into ``folder``."""
    (folder / "meshes").mkdir(exist_ok=True)
    for mesh in (MODELS / "meshes").iterdir():
        (folder / "meshes" / mesh.name).write_bytes(mesh.read_bytes())
    (folder / "piston.yaml").write_text((MODELS / "piston.yaml").read_text())


@dataclass
class Case:
    """One fuzz case: ``text`` of a model file; ``how`` says what was done (for reports)."""

    index: int
    seed_name: str
    how: str
    text: str


def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix]
    if isinstance(node, dict):
        for key, value in node.items():
            out.extend(_paths(value, (*prefix, key)))
    elif isinstance(node, list):
        for index, value in enumerate(node):
            out.extend(_paths(value, (*prefix, index)))
    return out


def _get(data: Any, path: tuple[Any, ...]) -> Any:
    for element in path:
        data = data[element]
    return data


def _mutate(rng: random.Random, data: Any) -> tuple[Any, str]:
    data = copy.deepcopy(data)
    paths = [p for p in _paths(data) if p]
    path = rng.choice(paths)
    parent, last = _get(data, path[:-1]), path[-1]
    action = rng.choice(["leaf", "leaf", "leaf", "delete", "key", "duplicate", "swap"])
    if action == "leaf":
        parent[last] = copy.deepcopy(rng.choice(HOSTILE))
    elif action == "delete":
        del parent[last]
    elif action == "key" and isinstance(parent[last], dict):
        parent[last][rng.choice(KEYS)] = copy.deepcopy(rng.choice(HOSTILE))
    elif action == "duplicate" and isinstance(parent, list):
        parent.insert(int(last), copy.deepcopy(parent[last]))
    elif action == "swap":
        other = rng.choice(paths)
        parent[last] = copy.deepcopy(_get(data, other)) if len(other) < 12 else None
    else:
        parent[last] = copy.deepcopy(rng.choice(HOSTILE))
        action = "leaf"
    return data, f"{action} at {'.'.join(map(str, path))}"


def _dump(data: Any) -> str:
    return yaml.safe_dump(data, sort_keys=False, allow_unicode=True, width=100)


def _damage(rng: random.Random, text: str) -> tuple[str, str]:
    kind = rng.choice(["insert", "insert", "truncate", "line"])
    at = rng.randrange(len(text) + 1)
    if kind == "insert":
        piece = rng.choice(TEXT_DAMAGE)
        return text[:at] + piece + text[at:], f"inserted {piece!r} at {at}"
    if kind == "truncate":
        return text[:at], f"truncated at {at}"
    lines = text.splitlines(keepends=True)
    k = rng.randrange(len(lines)) if lines else 0
    return "".join(lines[: k + 1] + lines[k:]), f"line {k + 1} twice"


def cases(seed: int, count: int) -> Iterator[Case]:
    """``count`` cases drawn from ``seed``."""
    rng = random.Random(seed)
    texts = seed_texts()
    parsed = {name: yaml.safe_load(text) for name, text in texts.items()}
    names = sorted(texts)
    for index in range(count):
        name = rng.choice(names)
        data, hows = parsed[name], []
        for _ in range(rng.choice([1, 1, 2, 3])):
            data, how = _mutate(rng, data)
            hows.append(how)
        try:
            text = _dump(data)
        except (ValueError, yaml.YAMLError):
            text = json.dumps(data, default=str)
        if rng.random() < 0.25:
            text, how = _damage(rng, text)
            hows.append(how)
        if rng.random() < 0.1:
            text = json.dumps(data, allow_nan=True, default=str)  # the JSON reader too
            hows.append("as JSON")
        yield Case(index, name, "; ".join(hows), text)


#: lines linkc may print on stderr
STDERR_LINE = re.compile(
    r"^(?:.+?:\d+(?::\d+)?: (?:error|warning|note): .+|[^:\n]+: (?:error|warning): .+"
    r"|linkc: (?:error|warning): .+|note: .+|wrote .+|warning: .+)$")
_SGR = re.compile(r"\x1b\[[0-9;]*m")
FORBIDDEN = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\u202a-\u202e\u2066-\u2069\u2028\u2029]")


def cli_problems(result: Any) -> list[str]:
    """What is wrong with one command-line run (empty when nothing is)."""
    stderr = result.stderr
    usage = result.exit_code == 2 and _SGR.sub("", stderr).startswith("Usage: ")
    if usage:  # typer's own usage error box may be coloured (no user text in its codes)
        stderr = _SGR.sub("", stderr)
    out = result.stdout + stderr
    problems = []
    if result.exit_code not in (0, 1, 2):
        problems.append(f"exit status {result.exit_code}")
    if "Traceback" in out or "RuntimeWarning" in out:
        problems.append("a traceback or a raw numpy warning")
    if FORBIDDEN.search(out):
        problems.append(f"a control character: {FORBIDDEN.search(out).group()!r}")
    for line in stderr.splitlines():
        if usage:
            break
        if line.strip() and not STDERR_LINE.match(line) and not line.startswith(" "):
            problems.append(f"stray stderr line {line[:200]!r}")
            break
    if result.exit_code and not stderr.strip():
        problems.append("failed without a message")
    return problems


#: command-line option values that have broken or could break a command
OPTION_VALUES = ["nan", "inf", "-inf", "1e308", "1e-320", "99999999999999999999", "-1", "0", "",
                 "x\n::error file=a::INJ", "\x1b[2J", "\u09ea", "1/0", "sqrt(-1)", "exp(1000)",
                 "10^300*10^300", "1e300", "{", "all", "nosuch", ",", "..", "=", "a=b=c"]


def option_runs(seed: int, count: int, model: Path, variable: str, link: str,
                motion: str) -> Iterator[list[str]]:
    """``count`` command lines of ``check``/``compile``/``pose``/``animate``/``kinematics``
    on ``model`` with hostile option values (``variable``, ``link``, ``motion``: names in
    the model, so that some values get past the name checks)."""
    rng = random.Random(seed)

    def value() -> str:
        return rng.choice(OPTION_VALUES)

    def assignment() -> str:
        return rng.choice([f"{variable}={value()}", f"{value()}={value()}", value()])

    options = {
        "compile": [lambda: ["--param", assignment()], lambda: ["--placement", value()],
                    lambda: ["--name", value()]],
        "pose": [lambda: ["--set", assignment()], lambda: ["--param", assignment()],
                 lambda: ["--marker-size", value(), "--markers", rng.choice(["all", link])],
                 lambda: ["--trace", f"{link}:{value()},0,0"], lambda: ["--viewpoint", value()],
                 lambda: ["--placement", f"{{translate: [{value()}, 0, 0]}}"],
                 lambda: ["--branch", rng.choice(["0", "-1", "99"])]],
        "animate": [lambda: ["--frames", value()], lambda: ["--resolution", value()],
                    lambda: ["--cycle-time", value()], lambda: ["--drive",
                                                                f"{variable}=0..{value()}"],
                    lambda: ["--keyframe", assignment(), "--keyframe", assignment()],
                    lambda: ["--trace", f"{link}:0,{value()},0"],
                    lambda: ["--marker-size", value(), "--markers", "all"]],
        "kinematics": [lambda: ["--frames", value(), "--drive", f"{variable}=0..1"],
                       lambda: ["--rate", assignment()], lambda: ["--point", value()],
                       lambda: ["--order", rng.choice(["0", "2", "9", value()])],
                       lambda: ["--time", f"0..{value()}"], lambda: ["--set", assignment()]],
    }
    for _ in range(count):
        command = rng.choice(sorted(options))
        args = [command, str(model)]
        for _ in range(rng.choice([1, 1, 2])):
            args += rng.choice(options[command])()
        if command == "animate" and not any(a in args for a in ("--drive", "--keyframe")):
            args += ["--motion", motion]
        if command == "animate":
            args += ["--json", "-"]
        if command == "kinematics":
            args += ["--link", link, "--json"]
        if command == "pose" and rng.random() < 0.5:
            args += ["--json"]
        yield args
