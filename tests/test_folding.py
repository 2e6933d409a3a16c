"""Generated kernels with their constants folded in (:mod:`linkc.compiler.folding`): the
same values bit for bit (up to the sign of a zero) as the generic kernel, on every bundled
model with a generated pose system and on a fresh one whose markers are rotated and offset;
fewer operations where markers are identities; anything outside the generator's grammar is
refused."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import linkc
from linkc.compiler.codegen import kernel_functions
from linkc.compiler.folding import FoldError, fold_constants
from linkc.numeric.single import SquareLayout

MODELS = sorted(Path(__file__).resolve().parent.parent.glob("models/*.yaml"))

FRESH = """
linkc: 1
name: TiltedRocker
workbench: frame
parameters: {r: 2.5, k: 7.0, m: 6.0, gx: 8.0, off: 0.0}
pairs:
  - {type: rotational, name: input, variables: [phi], lower: frame, upper: arm}
  - type: rotational
    name: elbow
    variables: [chi]
    lower: {link: arm, marker: {translate: [r, off, 0], rotate: {axis: z, angle: 90deg}}}
    upper: link
  - type: rotational
    name: base_b
    variables: [omega]
    lower: {link: frame, marker: {translate: [gx, 1.5, 0], rotate: {axis: z, angle: -40deg}}}
    upper: follower
  - type: rotational
    name: closing_pin
    variables: [eta]
    lower: {link: link, marker: {translate: [k, 0, 0]}}
    upper: {link: follower, marker: {translate: [m, off, 0], rotate: {axis: z, angle: 1e-20}}}
drive: {phi: 10deg, chi: 20deg, omega: 100deg}
"""


def _compare(lk) -> tuple[int, int]:
    """Outputs of the generic and the folded kernel on random coordinates (must be equal,
    zeros compared without their sign); returns (lines before, lines after)."""
    ps = lk.pose_system
    layout = SquareLayout(lk, lk.reference.p)
    src = ps.system._scalar.source
    folded = fold_constants(src, layout.c, layout.s)
    scalar, batch = kernel_functions(folded)
    rng = np.random.default_rng(7)
    x = rng.normal(scale=2.0, size=(64, ps.n_tree))
    cols = [x[:, i] for i in range(ps.n_tree)]
    want = ps.system._batch(cols, layout.c, layout.s)
    got = batch(cols, layout.c, layout.s)
    assert len(want) == len(got)
    for a, b in zip(want, got, strict=True):
        assert np.array_equal(np.broadcast_to(a, (64,)), np.broadcast_to(b, (64,)))
    row = x[3].tolist()
    assert scalar(row, [], []) == ps.system._scalar(row, layout.c, layout.s)
    return src.count("\n"), folded.count("\n")


@pytest.mark.parametrize("path", MODELS, ids=lambda p: p.stem)
def test_folded_kernel_same_values_on_bundled_models(path: Path) -> None:
    lk = linkc.compile_file(path)
    if lk.pose_system is None:
        pytest.skip("no generated pose system")
    before, after = _compare(lk)
    assert after <= before


def test_folded_kernel_fresh_model_and_identity_markers(tmp_path: Path) -> None:
    model = tmp_path / "tilted.yaml"
    model.write_text(FRESH)
    before, after = _compare(linkc.compile_file(model))
    assert after < before  # the zero offsets and the untransformed markers fold away
    fourbar = Path(__file__).resolve().parent.parent / "models/fourbar.yaml"
    before, after = _compare(linkc.compile_file(fourbar))
    assert after <= before - 10  # identity marker rotations: 48 lines -> 32


def test_fold_grammar_numbers_and_refusals() -> None:
    src = ("def kernel(x, c, s):\n    t0 = cos(x[0])\n    t1 = 1e+20*t0 - c[0]*t0 + c[1]\n"
           "    t2 = (-2.5)*t1 + s[0]*c[0]\n    t3 = c[1]*c[2] - t2\n    return [t3, t1, 0.0]\n")
    folded = fold_constants(src, [0.0, 3.0, 0.5], [4.0])
    scalar, _ = kernel_functions(folded)
    generic, _ = kernel_functions(src)
    for v in (0.3, -1.2, 2.0):
        assert scalar([v], [], []) == generic([v], [0.0, 3.0, 0.5], [4.0])
    assert "c[" not in folded and "s[" not in folded
    assert math.isfinite(scalar([0.1], [], [])[0])
    with pytest.raises(FoldError):
        fold_constants(src.replace("cos(x[0])", "x[0] / 2"), [0.0, 3.0, 0.5], [4.0])
    with pytest.raises(FoldError):
        fold_constants("def other(x):\n    return [x]\n", [], [])
