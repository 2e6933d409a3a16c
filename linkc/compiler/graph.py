"""The kinematic graph: links are vertices, kinematic pairs are edges.

Pairs are added in definition order, starting with the Base pair (Ground -> Workbench,
the ``placement:``). A pair whose two links are already connected closes a loop; the other
pairs form the spanning tree, which is rooted at the Ground link and traversed outwards.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from linkc.errors import CompileError, Location


@dataclass(frozen=True)
class Edge:
    """A kinematic pair as a graph edge between link indices ``lower`` and ``upper``."""

    pair: int  # index into the linkage's pair list (0 = Base pair)
    lower: int
    upper: int


@dataclass(frozen=True)
class TreeStep:
    """One spanning-tree edge, oriented away from Ground: ``child`` hangs on ``parent``.

    ``forward`` is True when the pair is traversed lower -> upper.
    """

    pair: int
    parent: int
    child: int
    forward: bool


@dataclass(frozen=True)
class KinematicGraph:
    """Links, the spanning tree (in traversal order) and the loop-closing pairs."""

    links: tuple[str, ...]
    edges: tuple[Edge, ...]
    tree: tuple[TreeStep, ...]  # parents always come before their children
    closing: tuple[int, ...]  # pair indices of loop-closing pairs, definition order
    parent_step: tuple[int, ...]  # per link: index into ``tree`` of the step reaching it (-1 root)

    def path(self, link: int) -> list[int]:
        """Tree steps from Ground to ``link``, as indices into ``tree``, root first."""
        out: list[int] = []
        while self.parent_step[link] >= 0:
            step = self.parent_step[link]
            out.append(step)
            link = self.tree[step].parent
        return out[::-1]

    def loop_path(self, pair: int) -> tuple[list[int], list[int]]:
        """The fundamental loop of closing pair ``pair``: tree steps from the common ancestor
        down to the lower link and down to the upper link."""
        edge = self.edges[pair]
        a, b = self.path(edge.lower), self.path(edge.upper)
        n = 0
        while n < min(len(a), len(b)) and a[n] == b[n]:
            n += 1
        return a[n:], b[n:]


def build_graph(
    links: list[str], pairs: list[tuple[str, str]], locations: list[Location]
) -> KinematicGraph:
    """Build the graph of ``pairs`` (lower, upper link names, definition order).

    ``links[0]`` is Ground. A pair joining two links already connected (through earlier
    pairs) closes a loop. Every link must end up connected to Ground.
    """
    index = {name: i for i, name in enumerate(links)}
    parent = list(range(len(links)))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    edges: list[Edge] = []
    tree_edges: list[int] = []
    closing: list[int] = []
    for k, (lo, up) in enumerate(pairs):
        e = Edge(k, index[lo], index[up])
        edges.append(e)
        ra, rb = find(e.lower), find(e.upper)
        if ra == rb:
            closing.append(k)
        else:
            parent[ra] = rb
            tree_edges.append(k)

    adjacency: dict[int, list[int]] = {i: [] for i in range(len(links))}
    for k in tree_edges:
        adjacency[edges[k].lower].append(k)
        adjacency[edges[k].upper].append(k)
    steps: list[TreeStep] = []
    parent_step = [-1] * len(links)
    seen = {0}
    queue = deque([0])
    while queue:
        link = queue.popleft()
        for k in adjacency[link]:
            e = edges[k]
            other = e.upper if e.lower == link else e.lower
            if other in seen:
                continue
            seen.add(other)
            parent_step[other] = len(steps)
            steps.append(TreeStep(k, link, other, e.lower == link))
            queue.append(other)
    floating = [links[i] for i in range(len(links)) if i not in seen]
    if floating:
        first = next(k for k, e in enumerate(edges) if links[e.lower] in floating
                     or links[e.upper] in floating)
        raise CompileError(
            f"link(s) {', '.join(repr(n) for n in floating)} not connected to the ground "
            f"link {links[0]!r}{_typo_hint(floating, [links[i] for i in sorted(seen)])}",
            locations[first],
        )
    return KinematicGraph(tuple(links), tuple(edges), tuple(steps), tuple(closing),
                          tuple(parent_step))


def _typo_hint(floating: list[str], connected: list[str]) -> str:
    """``"; did you mean 'Link1' for 'Lnik1'?"`` when a floating link's name is close to a
    connected one (a misspelt link makes a new, unconnected link), else ``""``."""
    from linkc.errors import did_you_mean

    for name in floating:
        hint = did_you_mean(name, connected)
        if hint:
            return f"{hint[:-1]} for {name!r}?"
    return ""
