"""``linkc graph``: the kinematic graph as Mermaid and Graphviz DOT."""

from __future__ import annotations

import shutil
import subprocess

import pytest
from conftest import MODELS, run_cli

import linkc
from linkc.export.graph import graph_text, linkage_graph


def _linkc(*args: str):
    """``linkc ARGS`` in-process."""
    return run_cli(list(args))


def test_crank_slider_graph_has_the_manuals_5_links_and_5_pairs() -> None:
    graph = linkage_graph(linkc.load(MODELS / "crank_slider.yaml"))
    assert graph.links == ("Ground", "Workbench", "Crank", "ConnectingRod", "Slider")
    assert [(e.lower, e.upper, e.loop_closing) for e in graph.edges] == [
        (0, 1, False), (1, 2, False), (2, 3, False), (3, 4, False), (1, 4, True)]
    assert graph.edges[4].label == "TranslationalJoint-4: translational (s)"
    assert graph_text(linkc.load(MODELS / "crank_slider.yaml")).splitlines()[-1] == (
        '  n1 -.-|"TranslationalJoint-4: translational (s)"| n4')


def test_mermaid_clusters_for_attached_instances() -> None:
    text = graph_text(linkc.load(MODELS / "v_engine.yaml"), "mermaid")
    lines = text.splitlines()
    assert lines[:2] == ["%% kinematic graph of V-Engine", "flowchart LR"]
    assert [ln.strip() for ln in lines if ln.strip().startswith("subgraph")] == [
        f'subgraph c{k}["piston{k + 1}"]' for k in range(4)]
    assert sum(" -.-|" in ln for ln in lines) == 4
    assert '  n1 ---|"piston2.Base-0: fixed"| n7' in lines
    assert '  n7 ---|"piston2.RotationalJoint-1: rotational (theta1)"| n8' in lines


def test_delta_robot_dot_has_five_dashed_edges_and_graphviz_accepts_it(tmp_path) -> None:
    result = _linkc("graph", str(MODELS / "delta_robot.yaml"), "--format", "dot",
                    "-o", str(tmp_path / "delta.dot"))
    assert result.exit_code == 0, result.stderr
    text = (tmp_path / "delta.dot").read_text()
    assert text.startswith('graph "DeltaRobot" {')
    assert text.count("style=dashed") == 5
    assert text.count(" -- ") == 1 + len(linkc.load(MODELS / "delta_robot.yaml").pairs)
    if shutil.which("dot") is None:
        pytest.skip("Graphviz 'dot' is not installed (apt-get install graphviz)")
    svg = subprocess.run(["dot", "-Tsvg", str(tmp_path / "delta.dot")], capture_output=True,
                         text=True, check=False)
    assert svg.returncode == 0, svg.stderr
    assert svg.stdout.count('stroke-dasharray="5,2"') == 5


def test_graphviz_accepts_nested_clusters() -> None:
    text = graph_text(linkc.load(MODELS / "v_engine.yaml"), "dot")
    assert text.count("subgraph cluster_") == 4
    if shutil.which("dot") is None:
        pytest.skip("Graphviz 'dot' is not installed (apt-get install graphviz)")
    svg = subprocess.run(["dot", "-Tsvg"], input=text, capture_output=True, text=True,
                         check=False)
    assert svg.returncode == 0, svg.stderr
    assert svg.stdout.count('class="cluster"') == 4


def test_bad_format_is_a_usage_error() -> None:
    result = _linkc("graph", str(MODELS / "fourbar.yaml"), "--format", "png")
    assert result.exit_code == 2
    assert "--format must be one of mermaid, dot, not 'png'" in result.stderr
