"""Hypothesis: arbitrary and mutated documents give a LinkcError or a model, nothing else."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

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


def run(data: Any) -> None:
    text = yaml.safe_dump(data, sort_keys=False, allow_unicode=True)
    try:
        source = load_text(text, "fuzz.yaml")
        resolve_source(source)
    except LinkcError:
        pass


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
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


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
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


def test_seeds_are_valid() -> None:
    assert len(SEEDS) >= 1
    for seed in SEEDS:
        text = yaml.safe_dump(seed, sort_keys=False)
        source = load_text(text, "seed.yaml")
        assert resolve_source(source, base_dir=ROOT / "models").name
