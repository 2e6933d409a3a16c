"""Checks shared by the resolved-linkage tests: printed branches evaluated by the plain
evaluator of ``arith.py`` against ``pose --branch K``, and closed-form motions against the
numeric solve continued along the same branch."""

from __future__ import annotations

import functools
import json
import math
from pathlib import Path

import numpy as np
from arith import evaluate_branch
from conftest import MODELS, run_cli

TOL = 1e-9


def wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def is_angle(lk, name: str) -> bool:
    from linkc.joint_types import get

    if name in lk.index:
        return lk.coordinate_kinds[lk.index[name]] == "R"
    for lp in lk.loops:
        if name in lp.closing_variables:
            return get(lp.joint_type).freedoms[lp.closing_variables.index(name)] == "R"
    raise KeyError(name)


def compile_fresh(folder: Path, name: str, text: str):
    """A model written fresh into ``folder``: ``(path, linkage, ClosedFormLinkage, the
    compile --closed-form JSON)``."""
    import linkc
    from linkc.symbolic.closed_form import ClosedFormLinkage

    path = folder / f"{name}.yaml"
    path.write_text(text)
    lk = linkc.compile_file(path)
    return path, lk, ClosedFormLinkage(lk), compile_closed_form(path)


def branches_of_modes(path: Path | str, lk, cf) -> list[int]:
    """For every assembly mode ``linkc modes`` lists at the drive values, the closed-form
    branch that places every link as it does (1e-9), sorted (StopIteration: none does).
    Link poses, not angles: a tree spherical pair may report its other Euler solution."""
    res = run_cli(["modes", str(path), "--json"])
    assert res.exit_code == 0, res.stderr
    modes = json.loads(res.stdout)["modes"]
    drive = {n: float(lk.reference.x[lk.index[n]]) for n in lk.driving_variables}
    poses = [cf.link_transforms(*cf.solve(drive, branch=k))[0] for k in range(len(cf.branches))]
    return sorted(next(k for k, t in enumerate(poses) if all(
        np.abs(t[i] - np.array(mode["links"][link])).max() < 1e-9
        for i, link in enumerate(lk.links))) for mode in modes)


def compile_closed_form(path: Path | str) -> dict:
    """``linkc compile PATH --closed-form`` (in-process) as a JSON document; for a bundled
    model (which no test rewrites) the command's output is the session's first run of it."""
    if Path(path).resolve().parent == MODELS:
        return json.loads(bundled_closed_form_text(Path(path).name))
    return json.loads(closed_form_text(path))


def closed_form_text(path: Path | str) -> str:
    """The output of ``linkc compile PATH --closed-form``, run now."""
    res = run_cli(["compile", str(path), "--closed-form"])
    assert res.exit_code == 0, res.stderr
    return res.stdout


@functools.cache
def bundled_closed_form_text(name: str) -> str:
    """:func:`closed_form_text` of ``models/<name>``, run once per session."""
    return closed_form_text(MODELS / name)


def inputs(lk) -> dict[str, float]:
    """Parameters, derived parameters and driving/frozen variables at the reference state."""
    values = lk.expression_values()
    names = [*lk.parameter_names, *lk.derived, *lk.driving_variables, *lk.frozen]
    return {n: values[n] for n in names}


def printed_values(doc: dict, k: int, env: dict[str, float]) -> dict[str, float]:
    """Every variable of combined branch ``k``, evaluated from the printed JSON text."""
    top = doc["closed_form"]
    unit_branch = dict(zip((u["index"] for u in top["units"]),
                           top["branches"][k]["unit_branches"], strict=True))
    parts = sorted((part for loop in doc["loops"] for part in loop["closed_form"]["parts"]
                    if part["accepted"]), key=lambda p: p["unit"])
    values = dict(env)
    out: dict[str, float] = {}
    for part in parts:
        record = part["branches"][unit_branch[part["unit"]]]
        got = evaluate_branch(record, values)
        values.update(got)
        out.update(got)
    return out


def assert_close(lk, name: str, got: float, want: float, what: str) -> None:
    diff = wrap(got - want) if is_angle(lk, name) else got - want
    assert abs(diff) < TOL, f"{what}: {name} = {got!r}, expected {want!r}"


def check_every_loop_solved(doc: dict) -> None:
    top = doc["closed_form"]
    assert top["available"], top["reason"]
    assert top["numeric_loops"] == []
    for loop in doc["loops"]:
        cf = loop["closed_form"]
        assert cf["solved"], (loop["pair"], cf["reason"])
        for part in cf["parts"]:
            assert part["accepted"]
            for b in part["branches"]:
                if b["valid"]:
                    assert b["verification"]["failures"] == 0
                    assert b["verification"]["real"] > 0


def check_printed_branches(path: Path | str, lk, doc: dict, cf, cli: bool = True) -> None:
    """Each combined branch from the printed text equals the closed-form pose on it (the
    code path of ``pose --branch K``); with ``cli`` also ``pose --branch K --json`` itself for
    the first, the reference and the last branch."""
    env = inputs(lk)
    count = len(doc["closed_form"]["branches"])
    assert count == len(cf.branches) > 0
    reference = doc["closed_form"]["reference_branch"]
    assert reference is not None
    drivers = {n: env[n] for n in lk.driving_variables}
    via_cli = sorted({0, reference, count - 1}) if cli else []
    for k in range(count):
        printed = printed_values(doc, k, env)
        assert set(printed) >= {v for lp in lk.loops for v in lp.loop_variables}
        try:
            pose = cf.pose(drivers, branch=k)
        except Exception:  # noqa: BLE001 - a branch not real at the drive values
            assert any(math.isnan(v) for v in printed.values()), f"branch {k} real in print"
            continue
        for name, value in printed.items():
            assert_close(lk, name, value, pose.variables[name], f"branch {k} (printed)")
        if k in via_cli:
            res = run_cli(["pose", str(path), "--branch", str(k), "--json"])
            assert res.exit_code == 0, res.stderr
            got = json.loads(res.stdout)
            assert got["closed_form"] == {"branch": k, "used": True}
            for name, value in printed.items():
                assert_close(lk, name, value, got["variables"][name], f"pose --branch {k}")
            assert got["residual"] < 1e-10


def driver_frames(lk, motion: str) -> np.ndarray:
    from linkc.numeric.motion import driver_frames as frames
    from linkc.numeric.motion import motion_from_document

    return frames(lk, motion_from_document(lk, motion))[0]


def check_motion_matches_numeric(lk, cf, d: np.ndarray, full: bool = True) -> int:
    """Every branch over the driver frames ``d`` (N, drivers): closed form == the numeric
    solve continued frame to frame from the branch's first real frame; the reference branch
    also reproduces the model's reference state. Returns the number of frames compared."""
    from linkc.compiler.model import State
    from linkc.numeric.pose import solve_pose

    names = lk.driving_variables
    compared = 0
    for k in range(len(cf.branches)):
        x, p = cf.solve({n: d[:, i] for i, n in enumerate(names)}, branch=k)
        real = ~np.isnan(x).any(axis=1)
        if k == cf.reference_branch and full:
            assert real.all(), "the reference branch is not real over the whole motion"
        if not real.any():
            continue
        f0 = int(np.argmax(real))
        if k == cf.reference_branch:  # the model's own assembly is on this branch
            ref = {n: float(lk.reference.x[lk.index[n]]) for n in names}
            xr, _ = cf.solve(ref, branch=k)
            diff = xr[0] - lk.reference.x
            for c, kind in enumerate(lk.coordinate_kinds):
                if kind == "R":
                    diff[c] = wrap(diff[c])
            assert np.abs(diff).max() < TOL, "the reference branch misses the reference state"
        start = State(x[f0].copy(), p)
        state = start
        for f in range(f0, d.shape[0]):
            if not real[f]:
                break
            values = {n: float(d[f, i]) for i, n in enumerate(names)}
            state = solve_pose(lk, values, start=state).state
            diff = state.x - x[f]
            for c, kind in enumerate(lk.coordinate_kinds):
                if kind == "R":
                    diff[c] = wrap(diff[c])
            assert np.abs(diff).max() < TOL, (f"branch {k} frame {f}: closed form differs "
                                              f"from the numeric pose by {np.abs(diff).max()}")
            compared += 1
    return compared


def shuffled_stephenson(folder: Path, loop_variables: dict[str, list[str]]) -> Path:
    """The bundled Stephenson six-bar with its pairs in another order (so other pairs close
    its loops), ``loop_variables`` set on the pairs named; written into ``folder``. Without
    loop variables the compiler drives it at its dyad's pivot O3."""
    import yaml

    doc = yaml.safe_load((MODELS / "stephenson_sixbar.yaml").read_text())
    pairs = doc["pairs"]
    for pair in pairs:
        pair.pop("loop_variables", None)
        if pair["name"] in loop_variables:
            pair["loop_variables"] = loop_variables[pair["name"]]
    doc["pairs"] = [pairs[k] for k in (6, 3, 0, 5, 2, 4, 1)]
    doc["name"] = "ShuffledStephenson"
    path = folder / "shuffled.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path
