"""Hypothesis: arbitrary and mutated documents go through the whole front end (load, validate,
resolve) and the compiler; each gives a compiled Linkage or a LinkcError, nothing else."""

from __future__ import annotations

import collections
import copy
import traceback
from pathlib import Path
from typing import Any

import pytest
import yaml
from conftest import examples
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from linkc.compiler.compile import compile_linkage
from linkc.compiler.load import resolve_source
from linkc.errors import LinkcError
from linkc.source import load_text

ROOT = Path(__file__).resolve().parent.parent
KEYS = [
    "linkc", "name", "units", "length", "ground", "workbench", "placement", "parameters",
    "derived", "implicit", "variables", "equations", "freeze", "pairs", "type", "lower",
    "upper", "link", "marker", "translate", "rotate", "axis", "angle", "origin", "z", "matrix",
    "in_place", "lower_frame", "upper_frame", "joint", "dh", "a", "d", "alpha", "theta",
    "limits", "pose", "loop_variables", "locking", "enforce_dof", "rotation", "translation",
    "drive", "geometry", "box", "size", "mesh", "color", "motions", "keyframes", "resolution",
    "trace", "point", "attach", "model", "as", "expect", "mobility", "q1", "l1", "Workbench",
]
WORDS = ["rotational", "revolute", "fixed", "spherical", "x", "z", "mm", "q1", "l1", "1/0",
         "sin(", "30deg", "pi/2", "q1 + l1", "__x", "a = b", "yellow", "../x.stl", "", "1e999"]
SCALARS = st.one_of(
    st.integers(-10**6, 10**6), st.floats(allow_nan=False, allow_infinity=False),
    st.booleans(), st.none(), st.sampled_from(WORDS), st.text(max_size=12),
)
NODES = st.recursive(
    SCALARS,
    lambda children: st.one_of(
        st.lists(children, max_size=5),
        st.dictionaries(st.one_of(st.sampled_from(KEYS), st.text(max_size=6)), children,
                        max_size=6),
    ),
    max_leaves=40,
)


DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)  # libyaml when built with it: faster

#: outcome -> count over this session's fuzzed documents (see test_the_fuzzers_reach_...)
OUTCOMES: collections.Counter[str] = collections.Counter()
#: one worker runs the whole file (xdist --dist loadgroup): test_the_fuzzers_reach_the_compiler
#: reads the outcomes of the fuzz tests above it, which it sees only in their process
pytestmark = pytest.mark.xdist_group("fuzz_documents")

#: Open compiler bugs this fuzzer found (exception class, function of linkc raising it) ->
#: what triggers it. Each has a strict-xfail reproducer below: when a bug is fixed its
#: reproducer passes, which fails the suite until the entry and the mark are removed. No
#: other exception is tolerated.
KNOWN_BUGS: dict[tuple[str, str], str] = {}


def _signature(error: BaseException) -> tuple[str, str]:
    """(exception class, innermost function of linkc or of its generated code)."""
    frames = [f for f in traceback.extract_tb(error.__traceback__)
              if "/linkc/" in f.filename or f.filename.startswith("<lambdifygenerated")]
    return type(error).__name__, frames[-1].name if frames else ""


def run(data: Any) -> str:
    """Load, validate, resolve and compile ``data`` (attachments and meshes relative to
    models/); the outcome: "compiled" or the LinkcError subclass raised. Any other exception
    propagates and fails the test (except the KNOWN_BUGS, counted as "known bug")."""
    text = yaml.dump(data, Dumper=DUMPER, sort_keys=False, allow_unicode=True)
    try:
        source = load_text(text, "fuzz.yaml")
        model = resolve_source(source, base_dir=ROOT / "models")
        compile_linkage(model)
        outcome = "compiled"
    except LinkcError as error:
        assert error.diagnostics and all(d.location.file for d in error.diagnostics)
        outcome = type(error).__name__
    except Exception as error:  # noqa: BLE001 - only the recorded open bugs pass
        if _signature(error) not in KNOWN_BUGS:
            raise
        outcome = "known bug"
    OUTCOMES[outcome] += 1
    return outcome


@settings(max_examples=examples(100), deadline=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(st.dictionaries(st.sampled_from(KEYS), NODES, max_size=8))
def test_arbitrary_documents(data: dict[str, Any]) -> None:
    run({"linkc": 1, "name": "F", **data} if data.get("linkc") is None else data)


def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix]
    if isinstance(node, dict):
        for key, value in node.items():
            out.extend(_paths(value, (*prefix, key)))
    elif isinstance(node, list):
        for index, value in enumerate(node):
            out.extend(_paths(value, (*prefix, index)))
    return out


def _mutate(data: Any, path: tuple[Any, ...], action: str, new: Any, key: str) -> Any:
    data = copy.deepcopy(data)
    if not path:
        return new if action == "replace" else data
    parent = data
    for element in path[:-1]:
        parent = parent[element]
    last = path[-1]
    if action == "delete":
        del parent[last]
    elif action == "replace":
        parent[last] = new
    elif isinstance(parent[last], dict):
        parent[last][key] = new
    elif isinstance(parent[last], list):
        parent[last].insert(0, new)
    else:
        parent[last] = [parent[last], new]
    return data


SEEDS = [yaml.safe_load((ROOT / "models" / name).read_text()) for name in
         sorted(p.name for p in (ROOT / "models").glob("*.yaml"))]


@settings(max_examples=examples(120), deadline=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_mutated_models(data: st.DataObject) -> None:
    seed = data.draw(st.sampled_from(SEEDS))
    mutated = seed
    for _ in range(data.draw(st.integers(1, 3))):
        path = data.draw(st.sampled_from(_paths(mutated)))
        action = data.draw(st.sampled_from(["delete", "replace", "insert"]))
        mutated = _mutate(mutated, path, action, data.draw(NODES),
                          data.draw(st.sampled_from(KEYS)))
    run(mutated)


#: replacement numbers: ordinary, zero, negative, tiny, huge
NUMBERS = st.one_of(
    st.sampled_from([0, 1, -1, 2, 0.5, 1e-9, -1e-9, 1e9, 1e300, -1e300]),
    st.integers(-1000, 1000), st.floats(-1000, 1000, allow_nan=False),
)
#: replacement texts besides the document's own strings (names, expressions)
TEXTS = ["0", "1/0", "0/0", "sqrt(-1)", "acos(2)", "log(0)", "1e308*10", "pi/2", "-90deg",
         "360deg", "1e-12", "x", "t", "l1*0", "sin(q1)", "atan2(0, 0)", "Workbench", "Ground"]


def _leaves(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    return [p for p in _paths(node, prefix) if not isinstance(_at(node, p), dict | list)]


def _at(node: Any, path: tuple[Any, ...]) -> Any:
    for element in path:
        node = node[element]
    return node


def _edit(data: Any, draw: Any) -> Any:
    """One schema-respecting edit: a number, a text or a flag changed in place, or a list
    entry deleted, duplicated or moved (pairs, markers, keyframes)."""
    data = copy.deepcopy(data)
    kind = draw(st.sampled_from(["leaf", "leaf", "list"]))
    if kind == "list":
        lists = [p for p in _paths(data) if isinstance(_at(data, p), list) and _at(data, p)]
        if not lists:
            return data
        items = _at(data, draw(st.sampled_from(lists)))
        i = draw(st.integers(0, len(items) - 1))
        action = draw(st.sampled_from(["delete", "duplicate", "move"]))
        if action == "delete":
            del items[i]
        elif action == "duplicate":
            items.insert(i, copy.deepcopy(items[i]))
        else:
            items.insert(draw(st.integers(0, len(items) - 1)), items.pop(i))
        return data
    leaves = _leaves(data)
    path = draw(st.sampled_from(leaves))
    old = _at(data, path)
    parent = _at(data, path[:-1])
    if isinstance(old, bool):
        new: Any = not old
    elif isinstance(old, int | float):
        new = draw(NUMBERS)
    else:
        own = sorted({v for p in leaves if isinstance(v := _at(data, p), str)})
        new = draw(st.sampled_from(own + TEXTS))
    parent[path[-1]] = new
    return data


@settings(max_examples=examples(100), deadline=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_edited_models_compile_or_fail_located(data: st.DataObject) -> None:
    mutated = data.draw(st.sampled_from(SEEDS))
    for _ in range(data.draw(st.integers(1, 3))):
        mutated = _edit(mutated, data.draw)
    run(mutated)


def test_the_fuzzers_reach_the_compiler() -> None:
    """Not vacuous: in this session the fuzzed documents both compiled and failed in the
    compiler (skipped when the fuzz tests above did not run)."""
    if sum(OUTCOMES.values()) == 0:
        pytest.skip("no fuzz test ran in this session")
    assert OUTCOMES["compiled"] > 0 and OUTCOMES["CompileError"] > 0, dict(OUTCOMES)


def test_seeds_are_valid() -> None:
    assert len(SEEDS) >= 1
    for seed in SEEDS:
        text = yaml.safe_dump(seed, sort_keys=False)
        source = load_text(text, "seed.yaml")
        assert resolve_source(source, base_dir=ROOT / "models").name


def _variant(model: str, old: str, new: str) -> str:
    text = (ROOT / "models" / model).read_text()
    assert old in text
    return text.replace(old, new)


FIXED_REPRODUCERS = {
    "IndexError-in-_assembly_error": _variant(
        "fourbar.yaml", "translate: [l0, 0, 0]}}", "translate: [l0, 0, 1e-9]}}"),
    "LinAlgError-in-_step": _variant("strut_rocker.yaml", "  L0: 90 ", "  L0: 0  "),
    # a huge number in a marker axis once became an exact integer numpy's sqrt refused
    "TypeError-in-_lambdifygenerated": (
        "linkc: 1\nname: Tilted\npairs:\n  - type: rotational\n    variables: [q]\n"
        "    lower: {link: Workbench, marker: {origin: [0, 0, 0], z: [1e300, 0, 1]}}\n"
        "    upper: arm\n"),
}


@pytest.mark.parametrize("name", sorted(FIXED_REPRODUCERS))
def test_fixed_bug_stays_fixed(name: str, tmp_path: Path) -> None:
    """Documents that once crashed the compiler now compile or fail located."""
    path = tmp_path / "bug.yaml"
    path.write_text(FIXED_REPRODUCERS[name])
    try:
        source = load_text(path.read_text(), str(path))
        compile_linkage(resolve_source(source, base_dir=ROOT / "models"))
    except LinkcError as error:
        assert error.location.file == str(path) and error.location.line > 0


#: the reproducer of each KNOWN_BUGS entry (empty while no bug is open)
BUG_REPRODUCERS: dict[tuple[str, str], str] = {}


@pytest.mark.parametrize(
    "bug", [pytest.param(key, id=f"{key[0]}-in-{key[1]}",
                         marks=pytest.mark.xfail(strict=True, reason=KNOWN_BUGS[key]))
            for key in sorted(KNOWN_BUGS)] or [
        pytest.param(None, id="none", marks=pytest.mark.skip(
            reason="no open compiler bug: the fuzzers' findings are all fixed"))])
def test_known_bug_reproducer(bug: tuple[str, str], tmp_path: Path) -> None:
    """Each open bug as a located error, as it should be (fails, with exactly the recorded
    exception, until the bug is fixed)."""
    path = tmp_path / "bug.yaml"
    path.write_text(BUG_REPRODUCERS[bug])
    try:
        source = load_text(path.read_text(), str(path))
        compile_linkage(resolve_source(source, base_dir=ROOT / "models"))
    except LinkcError as error:
        assert error.location.file == str(path) and error.location.line > 0
        return
    except Exception as error:  # noqa: BLE001
        assert _signature(error) == bug, _signature(error)  # this very bug, nothing else
        raise
    pytest.fail("compiled without an error")
