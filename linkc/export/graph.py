"""The kinematic graph (MakeLinkageGraph, ShowLinkageGraph) as Mermaid or Graphviz DOT text.

Links are the nodes, kinematic pairs the edges (the Base pair Ground -> Workbench included,
as in the manual's graph of the crank-slider: 5 links, 5 pairs), each labelled with its
name, type and joint variables. Loop-closing pairs are drawn dashed. Links of attached
instances (``attach:``) are grouped in one cluster (subgraph) per instance, nested as the
instances are; inside a cluster a link is labelled with its unqualified name.
Output is deterministic: links and pairs in definition order.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from linkc.compiler.resolved import ResolvedModel

if TYPE_CHECKING:  # pragma: no cover - typing only
    from pathlib import Path

    from linkc.export.registry import ExportRequest

FORMATS = ("mermaid", "dot")


@dataclass(frozen=True)
class GraphEdge:
    """One pair as an edge between link indices ``lower`` and ``upper``."""

    lower: int
    upper: int
    label: str  # "name: type (variables)"
    loop_closing: bool


@dataclass(frozen=True)
class LinkageGraph:
    """Nodes (link names), edges and the instance clusters (prefix -> parent prefix)."""

    name: str
    links: tuple[str, ...]
    edges: tuple[GraphEdge, ...]
    clusters: dict[str, str]  # instance prefix -> enclosing prefix ("" at top level)

    def cluster_of(self, link: str) -> str:
        """The innermost instance prefix ``link`` belongs to ("" for the host's own links)."""
        best = ""
        for prefix in self.clusters:
            if link.startswith(prefix + ".") and len(prefix) > len(best):
                best = prefix
        return best

    def label_of(self, link: str) -> str:
        cluster = self.cluster_of(link)
        return link[len(cluster) + 1:] if cluster else link


def linkage_graph(model: ResolvedModel) -> LinkageGraph:
    """The kinematic graph of a resolved model (attachments inlined). Raises CompileError
    when a link is not connected to the ground."""
    from linkc.compiler.graph import build_graph
    from linkc.compiler.pairs import base_pair

    pairs = [base_pair(model), *model.pairs]
    links = [model.ground, model.workbench]
    for pr in model.pairs:
        for link in (pr.lower, pr.upper):
            if link not in links:
                links.append(link)
    graph = build_graph(links, [(p.lower, p.upper) for p in pairs], [p.location for p in pairs])
    closing = set(graph.closing)
    edges = []
    for k, (pr, edge) in enumerate(zip(pairs, graph.edges, strict=True)):
        label = f"{pr.name}: {pr.type}"
        if pr.variables:
            label += f" ({', '.join(pr.variables)})"
        edges.append(GraphEdge(edge.lower, edge.upper, label, k in closing))
    clusters: dict[str, str] = {}
    for inst in model.instances:
        parent = ""
        for other in clusters:
            if inst.prefix.startswith(other + ".") and len(other) > len(parent):
                parent = other
        clusters[inst.prefix] = parent
    return LinkageGraph(model.name, tuple(links), tuple(edges), clusters)


def graph_text(model: ResolvedModel, fmt: str = "mermaid") -> str:
    """The kinematic graph of ``model`` as ``"mermaid"`` (flowchart) or ``"dot"`` text."""
    graph = linkage_graph(model)
    if fmt == "dot":
        return to_dot(graph)
    if fmt == "mermaid":
        return to_mermaid(graph)
    raise ValueError(f"unknown graph format {fmt!r} (use one of {', '.join(FORMATS)})")


def _children(graph: LinkageGraph, parent: str) -> list[str]:
    return [p for p, up in graph.clusters.items() if up == parent]


def _members(graph: LinkageGraph, cluster: str) -> list[int]:
    return [i for i, link in enumerate(graph.links) if graph.cluster_of(link) == cluster]


# ---------------------------------------------------------------------------- Mermaid
def _mermaid_text(text: str) -> str:
    return text.replace('"', "#quot;")


def to_mermaid(graph: LinkageGraph) -> str:
    """A Mermaid ``flowchart`` (renders on GitHub inside a ```mermaid block)."""
    lines = [f"%% kinematic graph of {_mermaid_text(graph.name)}", "flowchart LR"]
    ids = {prefix: f"c{i}" for i, prefix in enumerate(graph.clusters)}

    def emit(cluster: str, indent: str) -> None:
        for i in _members(graph, cluster):
            lines.append(f'{indent}n{i}["{_mermaid_text(graph.label_of(graph.links[i]))}"]')
        for child in _children(graph, cluster):
            label = child[len(cluster) + 1:] if cluster else child
            lines.append(f'{indent}subgraph {ids[child]}["{_mermaid_text(label)}"]')
            emit(child, indent + "  ")
            lines.append(f"{indent}end")

    emit("", "  ")
    for e in graph.edges:
        link = "-.-" if e.loop_closing else "---"
        lines.append(f'  n{e.lower} {link}|"{_mermaid_text(e.label)}"| n{e.upper}')
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------- DOT
def _dot_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def to_dot(graph: LinkageGraph) -> str:
    """An undirected Graphviz graph; clusters are ``subgraph cluster_<n>``."""
    lines = [f"graph {_dot_string(graph.name)} {{", "  graph [rankdir=LR];",
             "  node [shape=box, style=rounded];"]
    ids = {prefix: f"cluster_{i}" for i, prefix in enumerate(graph.clusters)}

    def emit(cluster: str, indent: str) -> None:
        for i in _members(graph, cluster):
            link = graph.links[i]
            label = _dot_string(graph.label_of(link))
            lines.append(f"{indent}{_dot_string(link)} [label={label}];")
        for child in _children(graph, cluster):
            label = child[len(cluster) + 1:] if cluster else child
            lines.append(f"{indent}subgraph {ids[child]} {{")
            lines.append(f"{indent}  label={_dot_string(label)};")
            emit(child, indent + "  ")
            lines.append(f"{indent}}}")

    emit("", "  ")
    for e in graph.edges:
        style = ", style=dashed" if e.loop_closing else ""
        lines.append(f"  {_dot_string(graph.links[e.lower])} -- "
                     f"{_dot_string(graph.links[e.upper])} [label={_dot_string(e.label)}{style}];")
    lines.append("}")
    return "\n".join(lines) + "\n"


def render_dot(request: ExportRequest, path: Path) -> str:
    """The registry's Graphviz DOT renderer of the request's resolved model."""
    return graph_text(request.model, "dot")


def render_mermaid(request: ExportRequest, path: Path) -> str:
    """The registry's Mermaid renderer of the request's resolved model."""
    return graph_text(request.model, "mermaid")
