"""Compiler acceptance: the manual's worked examples (issue 3)."""

from __future__ import annotations

import json
import math
import textwrap

import numpy as np
import pytest
from conftest import MODELS, compiled, run_cli

import linkc
from linkc.errors import CompileError, SolveError
from linkc.numeric.pose import solve_pose


def write(tmp_path, text: str, name: str = "m.yaml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text).lstrip())
    return path


def test_fourbar_structure():
    lk = compiled("fourbar.yaml")
    assert lk.mobility == 1
    assert lk.driving_variables == ("theta1",)
    assert len(lk.loops) == 1
    loop = lk.loops[0]
    assert len(loop.equations_generated) == 5
    assert len(loop.selected) == 2
    assert loop.loop_variables == ("theta2", "theta3")
    assert loop.closing_variables == ("theta4",)


def test_fourbar_pose_matches_manual_branch():
    lk = compiled("fourbar.yaml")
    pose = solve_pose(lk, {"theta1": math.radians(45)})
    assert pose.variables["theta2"] == pytest.approx(0.40727, abs=5e-6)
    assert pose.variables["theta3"] == pytest.approx(-2.21875, abs=5e-6)
    assert pose.residual < 1e-10
    # independent recomputation: the rocker end reaches D = (l0, 0)
    t1, t2, t3 = (pose.variables[k] for k in ("theta1", "theta2", "theta3"))
    bx = 5 * math.cos(t1) + 10 * math.cos(t1 + t2) + 15 * math.cos(t1 + t2 + t3)
    by = 5 * math.sin(t1) + 10 * math.sin(t1 + t2) + 15 * math.sin(t1 + t2 + t3)
    assert (bx, by) == pytest.approx((15.0, 0.0), abs=1e-10)


def test_fourbar_placement_rotates_links_not_joints():
    lk = compiled("fourbar.yaml")
    base = solve_pose(lk, {"theta1": math.radians(45)})
    turned = solve_pose(lk, {"theta1": math.radians(45)}, {"phi": math.radians(30)})
    for k in ("theta1", "theta2", "theta3", "theta4"):
        assert turned.variables[k] == pytest.approx(base.variables[k], abs=1e-10)
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    rz = np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    np.testing.assert_allclose(turned.links[0], np.eye(4))  # Ground stays
    for i in range(1, len(lk.links)):
        np.testing.assert_allclose(turned.links[i], rz @ base.links[i], atol=1e-10)


def test_crank_slider_exact_root():
    lk = compiled("crank_slider.yaml")
    pose = solve_pose(lk, {"theta1": math.radians(30)})
    assert pose.variables["theta2"] == pytest.approx(-0.776279, abs=5e-7)
    assert pose.variables["theta3"] == pytest.approx(math.asin(0.25), abs=1e-9)
    assert pose.residual < 1e-10


def test_puma_origins_at_zero():
    lk = compiled("puma560.yaml")
    assert lk.mobility == 6 and not lk.loops
    pose = solve_pose(lk, {f"q{i}": 0.0 for i in range(1, 7)})
    origin = {n: pose.links[i][:3, 3] for i, n in enumerate(lk.links)}
    np.testing.assert_allclose(origin["link2"], [400, 200, 500], atol=1e-9)
    np.testing.assert_allclose(origin["link3"], [400, 175, 500], atol=1e-9)
    np.testing.assert_allclose(origin["link4"], [400, 175, 825], atol=1e-9)


def test_delta_robot_loops_and_mobility():
    lk = compiled("delta_robot.yaml")
    assert len(lk.loops) == 5
    assert all(len(lp.selected) == 3 for lp in lk.loops)
    assert lk.mobility == 9
    assert set(lk.driving_variables[:3]) == {"q1", "q2", "q3"}
    spins = {"psi1A", "psi1B", "psi2A", "psi2B", "psi3A", "psi3B"}
    assert set(lk.driving_variables[3:]) == spins


def test_delta_robot_frozen_spins(tmp_path):
    text = (MODELS / "delta_robot.yaml").read_text()
    assert "\nfreeze:" not in text
    text += "\nfreeze: [psi1A, psi1B, psi2A, psi2B, psi3A, psi3B]\n"
    text = text.replace("mobility: 9", "mobility: 3")
    path = tmp_path / "delta_frozen.yaml"
    path.write_text(text)
    lk = linkc.compile_file(path)
    assert lk.mobility == 3
    assert lk.driving_variables == ("q1", "q2", "q3")
    platform = lk.link_index["movingPlatform"]
    p0 = solve_pose(lk, {}).links[platform][:3, 3]
    p1 = solve_pose(lk, {"q1": 0.1, "q2": -0.05, "q3": 0.08})
    assert p1.residual < 1e-10
    assert np.linalg.norm(p1.links[platform][:3, 3] - p0) > 1e-2


def test_cardan_shaft_closing_pair():
    lk = compiled("cardan_shaft.yaml")
    assert lk.mobility == 1
    (loop,) = lk.loops
    assert len(loop.equations_generated) == 5 and len(loop.selected) == 4


TRIANGLE = """
    linkc: 1
    name: Triangle
    workbench: base
    parameters: {a: 3, b: 4, c: 5}
    pairs:
      - {type: rotational, variables: [q1], lower: base, upper: l1}
      - type: rotational
        variables: [q2]
        lower: {link: l1, marker: {translate: [a, 0, 0]}}
        upper: l2
      - type: rotational
        variables: [q3]
        lower: {link: base, marker: {translate: [c, 0, 0]}}
        upper: {link: l2, marker: {translate: [b, 0, 0]}}
        {locking}
    drive: {q1: 50deg, q2: 90deg}
"""


def test_lockup_is_a_located_error(tmp_path):
    path = write(tmp_path, TRIANGLE.replace("{locking}", ""))
    with pytest.raises(CompileError) as err:
        linkc.compile_file(path)
    assert "mobility 0" in err.value.message
    assert err.value.location.line == 11  # the closing pair's mapping
    path = write(tmp_path, TRIANGLE.replace("{locking}", "locking: true"), "locked.yaml")
    lk = linkc.compile_file(path)
    assert lk.mobility == 0
    assert solve_pose(lk).residual < 1e-10


def test_negative_mobility_is_an_error(tmp_path):
    text = TRIANGLE.replace("{locking}", "enforce_dof: {rotation: 3, translation: 3}")
    path = write(tmp_path, text)
    with pytest.raises(CompileError) as err:
        linkc.compile_file(path)
    assert "negative mobility" in err.value.message
    assert err.value.location.line == 11


def test_unassemblable_is_located(tmp_path):
    path = write(tmp_path, TRIANGLE.replace("{locking}", "locking: true").replace("c: 5", "c: 9"))
    with pytest.raises(CompileError) as err:
        linkc.compile_file(path)
    assert "cannot be assembled" in err.value.message
    assert err.value.location.line == 11


def test_unreachable_pose_exits_1_without_traceback():
    out = run_cli(["pose", MODELS / "fourbar.yaml", "--param", "l1=12", "--set",
                   "theta1=180deg"])
    assert out.exit_code == 1, out.stderr
    assert "Traceback" not in out.stderr
    assert "cannot close at theta1 = 180deg" in out.stderr
    assert "RotationalJoint-4" in out.stderr and "residual" in out.stderr
    assert "fourbar.yaml:" in out.stderr


def test_unreachable_pose_api():
    lk = compiled("fourbar.yaml")
    with pytest.raises(SolveError):
        solve_pose(lk, {"theta1": math.pi}, {"l1": 12.0})


def test_compile_output_is_deterministic():
    """Two compilations from scratch (not the shared cached model) print the same bytes."""
    runs = [run_cli(["compile", MODELS / name]) for name in ("fourbar.yaml", "fourbar.yaml")]
    assert [r.exit_code for r in runs] == [0, 0]
    assert runs[0].stdout_bytes == runs[1].stdout_bytes
    assert b'"mobility": 1' in runs[0].stdout_bytes


@pytest.mark.parametrize("name", sorted(p.name for p in MODELS.glob("*.yaml")))
def test_symbolic_and_numeric_agree(name):
    import sympy

    from linkc.expr import symbol

    lk = compiled(name)
    rng = np.random.default_rng(5)
    sym = lk.symbolic
    subs_params = dict(zip((symbol(n) for n in lk.parameter_names), lk.reference.p, strict=True))
    for _ in range(2):
        x = lk.reference.x + rng.normal(scale=0.3, size=lk.reference.x.shape)
        numeric = lk.link_transforms(lk.reference.with_x(x))
        values = {symbol(n): x[i] for i, n in enumerate(lk.coordinates)}
        values.update(subs_params)
        values.update({k: v.xreplace(subs_params) for k, v in sym.derived_substitution.items()})
        for i, link in enumerate(lk.links):
            m = sym.link_transforms[link].xreplace(values)
            got = np.array(m.evalf(), dtype=float)
            np.testing.assert_allclose(got, numeric[i], atol=1e-12 * max(1.0, lk.length_scale))
        es = lk.kernel.relative_poses(x[None, : lk.n_tree], lk.reference.p)
        for li in range(len(lk.loops)):
            eqs = sym.generated_equations(li)
            gen = lk.loops[li].equations_generated
            for q, e in zip(gen, eqs, strict=True):
                got = float(sympy.N(e.xreplace(values)))
                assert got == pytest.approx(es[li][0, q.i, q.j], abs=1e-12 * lk.length_scale)


@pytest.mark.parametrize("name", sorted(p.name for p in MODELS.glob("*.yaml")))
def test_generated_kernels_agree_with_matrix_kernel(name):
    """The straight-line pose system and forward kinematics equal the generic 4x4 kernel;
    the analytic Jacobian equals central differences of the residual."""
    lk = compiled(name)
    rng = np.random.default_rng(11)
    x = lk.reference.x + rng.normal(scale=0.2, size=(4, lk.reference.x.size))
    p = lk.reference.p
    rows = [list(r) for r in lk.rows]
    f0, j0, es0 = lk.kernel.closure(x[:, : lk.n_tree], p, rows)
    mats, scalars = lk.kernel.constants(p)
    for batch in (x, x[:1]):
        f1, j1 = lk.pose_system.evaluate(batch, mats, scalars)
        n = batch.shape[0]
        np.testing.assert_allclose(f1, f0[:n], atol=1e-12)
        np.testing.assert_allclose(j1, j0[:n, :, : lk.n_tree], atol=1e-12)
        t1, es1 = lk.forward(batch, p)
        t0, _ = lk.kernel.forward(batch[:, : lk.n_tree], p)
        np.testing.assert_allclose(t1, t0, atol=1e-9 * max(1.0, lk.length_scale))
        for e0, e1 in zip(es0, es1, strict=True):
            np.testing.assert_allclose(e1, e0[:n], atol=1e-9 * max(1.0, lk.length_scale))
    h = 1e-6
    for k in range(lk.n_tree):
        xp, xm = x[:1].copy(), x[:1].copy()
        xp[0, k] += h
        xm[0, k] -= h
        fd = (lk.pose_system.evaluate(xp, mats, scalars)[0]
              - lk.pose_system.evaluate(xm, mats, scalars)[0]) / (2 * h)
        np.testing.assert_allclose(j0[0, :, k], fd[0], atol=1e-6)


def test_non_rigid_marker_is_located_at_its_pair(tmp_path):
    path = write(tmp_path, """
        linkc: 1
        name: Bad
        pairs:
          - {type: rotational, variables: [q0], lower: Workbench, upper: l0}
          - type: rotational
            variables: [q1]
            lower: l0
            upper: {link: l1, marker: {matrix: [[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}}
    """)
    with pytest.raises(CompileError) as err:
        linkc.compile_file(path)
    assert "pair 'RotationalJoint-2' is not a rigid transform" in err.value.message
    assert (err.value.location.line, err.value.location.column) == (5, 5)


@pytest.mark.parametrize(
    ("option", "expected"),
    [
        ("theta1=1+", "<--set theta1>:1:10: error: unexpected end of expression"),
        ("theta2=1", "linkc: error: 'theta2' is a loop variable"),
        ("thta1=1", "did you mean 'theta1'?"),
    ],
)
def test_bad_pose_options_are_usage_errors(option, expected):
    out = run_cli(["pose", MODELS / "fourbar.yaml", "--set", option])
    assert out.exit_code == 2
    assert expected in out.stderr
    assert "Traceback" not in out.stderr


BARELY_REACHING = """
    linkc: 1
    name: BarelyReaching
    parameters: {a: 5, b: 10, c: 15.000000001, d: 30}
    pairs:
      - {type: rotational, variables: [t1], lower: Workbench, upper: crank}
      - type: rotational
        variables: [t2]
        lower: {link: crank, marker: {translate: [a, 0, 0]}}
        upper: coupler
      - type: rotational
        variables: [t3]
        lower: {link: coupler, marker: {translate: [b, 0, 0]}}
        upper: rocker
      - type: rotational
        variables: [t4]
        lower: {link: Workbench, marker: {translate: [d, 0, 0]}}
        upper: {link: rocker, marker: {translate: [c, 0, 0]}}
    drive: {t1: 0, t2: -0.00003, t3: 0.00005}
"""


def test_redundancy_check_is_unchecked_when_no_sample_recloses(tmp_path):
    """A four-bar whose links barely reach across the frame (a + b + c = d + 1e-9) closes
    only for |t1| <= sqrt(2e-9 (d - a) / (a d)) = 1.8e-5 rad, less than the redundancy
    check's random move of the driver: no sample re-closes, so the dropped equations are
    never evaluated and the residual is unknown (null), not 0."""
    path = write(tmp_path, BARELY_REACHING)
    lk = linkc.compile_file(path)
    (loop,) = lk.loops
    assert len(loop.selected) == 2 and len(loop.dropped) == 3
    assert loop.redundancy_residual is None
    t1_max = math.sqrt(2e-9 * (30 - 5) / (5 * 30))
    with pytest.raises(SolveError):
        solve_pose(lk, {"t1": 2 * t1_max})
    assert solve_pose(lk, {"t1": t1_max / 2}).residual < 1e-10
    result = run_cli(["compile", path])
    assert result.exit_code == 0, result.stderr
    assert json.loads(result.stdout)["loops"][0]["redundancy_residual"] is None
    # an ordinary four-bar is checked: its dropped equations vanish at the sampled poses
    checked = json.loads(run_cli(["compile", MODELS / "fourbar.yaml"]).stdout)["loops"][0]
    assert isinstance(checked["redundancy_residual"], float)
    assert checked["redundancy_residual"] < 1e-9
