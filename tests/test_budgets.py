"""Resource budgets (linkc/budgets.py) and non-blocking reads (linkc/files.py), issue 15."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

from linkc import budgets, files
from linkc.errors import ArgumentError, Location, SemanticError, UsageError
from linkc.expr import parse_expression, symbol


def naive_size(expr) -> int:
    """Tree size by plain recursion (exponential on shared subtrees; small inputs only)."""
    return 1 + sum(naive_size(a) for a in expr.args)


@pytest.mark.parametrize("text", ["1", "x", "x + y*z", "sin(x)^2 + cos(x)^2", "x*(x + 1)*(x + 2)",
                                  "atan2(y, x) - max(x, y, 3)", "((x + 1)^2 + 1)^2"])
def test_tree_size_is_the_plain_recursive_count(text: str) -> None:
    expr = parse_expression(text)
    assert budgets.tree_size(expr) == naive_size(expr)


def test_tree_size_counts_shared_subtrees_and_stand_ins() -> None:
    x = symbol("x")
    e = x
    for _ in range(60):  # a graph of ~200 nodes whose tree is astronomically large
        e = e + e * e
    # e_1 = x + x^2 has 5 nodes; then e_i = Add(*e_(i-1).args, Pow(e_(i-1), 2)) (sympy
    # flattens the sum): s_i = (s - 1) + (s + 2) + 1 = 2 s + 2, so s_i = 7 * 2^(i-1) - 2
    assert budgets.tree_size(e) == 7 * 2**59 - 2
    d = symbol("d")
    assert budgets.tree_size(d + 1, {d: 50}) == 1 + 50 + 1
    assert budgets.largest_contribution(d * x + 1, {d: 50, x: 3}) == d


def test_check_expression_names_the_culprit() -> None:
    d, e = symbol("d"), symbol("e")
    with pytest.raises(SemanticError) as info:
        budgets.check_expression(d + e, {d: 20_000, e: 3}, Location("m.yaml", 4, 5),
                                 "the marker")
    assert info.value.location == Location("m.yaml", 4, 5)
    assert info.value.message == (
        "the marker is too large with its derived parameters substituted (through the "
        "derived parameter 'd'): 20,004 nodes, more than the budget of 10,000 (raise it with "
        "the environment variable LINKC_MAX_EXPRESSION_NODES=N)")
    assert budgets.check_expression(d + e, {d: 9_000, e: 3}, Location(), "it") == 9_004


def test_environment_overrides(monkeypatch) -> None:
    assert budgets.MOTION_FRAMES.value == 100_000
    monkeypatch.setenv("LINKC_MAX_MOTION_FRAMES", "2_000_000")
    assert budgets.MOTION_FRAMES.value == 2_000_000
    budgets.check_frames(2_000_000)
    with pytest.raises(SemanticError, match="2,000,001 frames, more than the budget of "
                                            "2,000,000"):
        budgets.check_frames(2_000_001)
    for bad in ("0", "-5", "1e6", "many", "\u0665"):
        monkeypatch.setenv("LINKC_MAX_MOTION_FRAMES", bad)
        with pytest.raises(UsageError, match="LINKC_MAX_MOTION_FRAMES must be a positive"):
            budgets.check_environment()


def test_every_budget_is_documented_in_the_readme() -> None:
    readme = (Path(__file__).resolve().parent.parent / "README.md").read_text()
    for budget in budgets.ALL:
        assert f"`{budget.variable}` | {budget.default:,}" in readme, budget.variable


def test_cycle_time_range() -> None:
    assert budgets.check_cycle_time(2.5) == 2.5
    for bad in (0.0, -1.0, float("inf"), float("nan"), 2e9):
        with pytest.raises(SemanticError, match="cycle_time must be a positive number"):
            budgets.check_cycle_time(bad)
    with pytest.raises(ArgumentError):  # an argument of the caller: the CLI makes it exit 2
        budgets.check_cycle_time(float("inf"), usage=True, what="--cycle-time")


def test_scene_budget_counts_every_item() -> None:
    scene = budgets.SceneBudget()
    scene.add(150_000)
    assert scene.remaining() == 50_000
    with pytest.raises(SemanticError, match="200,001 triangles"):
        scene.add(50_001, Location("m.yaml", 3, 1))


def test_the_output_budget_counts_frames_times_links() -> None:
    budgets.check_output(40_000, 5, "a.json")
    with pytest.raises(ArgumentError, match="a.json: 40,001 frames of 5 links is too large: "
                                         "200,005 frame-links"):
        budgets.check_output(40_001, 5, "a.json")


# -- files.py ------------------------------------------------------------------------------------
def test_read_regular_reads_at_most_the_limit(tmp_path: Path) -> None:
    path = tmp_path / "m.yaml"
    path.write_bytes(b"x" * 3_000_000)
    assert len(files.read_regular(path, 2_500_001)) == 2_500_001
    assert files.node_kind(path) is None and files.node_kind(tmp_path / "no") == "missing"


def test_read_regular_refuses_what_is_not_a_file(tmp_path: Path) -> None:
    os.mkfifo(tmp_path / "pipe.yaml")
    with pytest.raises(files.NotRegularFile) as info:
        files.read_regular(tmp_path / "pipe.yaml", 10)
    assert info.value.kind == "a FIFO (named pipe)"
    with pytest.raises(files.NotRegularFile, match="a directory"):
        files.read_regular(tmp_path, 10)
    with pytest.raises(ValueError):
        files.read_regular("a\0b", 10)


def test_a_fifo_swapped_in_after_the_stat_does_not_block(tmp_path: Path, monkeypatch) -> None:
    fifo = tmp_path / "race.yaml"
    os.mkfifo(fifo)
    real_stat = os.stat

    class Regular:
        st_mode = stat.S_IFREG | 0o644

    def lying_stat(path, *args, **kwargs):  # the node was a file when it was looked at
        return Regular() if os.fspath(path) == str(fifo) else real_stat(path, *args, **kwargs)

    monkeypatch.setattr(files.os, "stat", lying_stat)
    with pytest.raises(files.NotRegularFile, match="FIFO"):
        files.read_regular(fifo, 10)  # O_NONBLOCK open, then fstat sees the FIFO
