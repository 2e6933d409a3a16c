"""Block structure of sparse square systems (Dulmage-Mendelsohn fine decomposition).

A closure system ``J_u dx = b`` over the unknown columns ``u`` has a fixed sparsity pattern.
A maximum matching of rows to unknown columns and the strongly connected components of the
resulting dependency graph order it block lower-triangular: each block's unknowns follow
from its own rows once the unknowns of earlier blocks are known. Independent loops are
separate blocks; a chain of coupled loops is a sequence of small blocks; so one linear solve
costs the sum of the blocks' small dense solves, linear in the number of loops. The blocks
of one dependency level (a block's level is one more than its deepest dependency's) and one
size are solved together as one stacked batch (in closed form up to 3x3,
:mod:`linkc.numeric.small`): N independent loops cost one batched solve, not N.

Pure Python and numpy (no scipy on the start-up path); built once per linkage.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from linkc.numeric.core import stacked_solve
from linkc.numeric.small import CRAMER_MAX, SmallLinear, small_orientation, small_solve

#: unknowns above which motions use the block solver (below, one dense solve is cheaper)
BLOCK_MIN = 32


def _matching(adj: list[list[int]], n_cols: int) -> list[int] | None:
    """A perfect matching row -> column (``match[r]``) by augmenting paths, or ``None``
    when the pattern is structurally singular."""
    col_of: list[int] = [-1] * len(adj)
    row_of: list[int] = [-1] * n_cols
    for r, cols in enumerate(adj):  # greedy start: most rows match their first free column
        for c in cols:
            if row_of[c] < 0:
                col_of[r], row_of[c] = c, r
                break
    for root in range(len(adj)):
        if col_of[root] >= 0:
            continue
        # iterative DFS for an augmenting path from ``root``
        parent_row: dict[int, int] = {}
        stack = [(root, 0)]
        seen: set[int] = set()
        found = -1
        while stack and found < 0:
            r, i = stack.pop()
            if i < len(adj[r]):
                stack.append((r, i + 1))
                c = adj[r][i]
                if c in seen:
                    continue
                seen.add(c)
                parent_row[c] = r
                if row_of[c] < 0:
                    found = c
                else:
                    stack.append((row_of[c], 0))
        if found < 0:
            return None
        c = found
        while c >= 0:  # flip the path
            r = parent_row[c]
            prev = col_of[r]
            col_of[r], row_of[c] = c, r
            c = prev
    return col_of


def _components(edges: list[list[int]]) -> list[list[int]]:
    """Strongly connected components (iterative Tarjan); a component comes after every
    component it has an edge to (dependencies first)."""
    n = len(edges)
    index = [-1] * n
    low = [0] * n
    on = [False] * n
    stack: list[int] = []
    out: list[list[int]] = []
    counter = 0
    for start in range(n):
        if index[start] >= 0:
            continue
        work = [(start, 0)]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on[start] = True
        while work:
            v, i = work.pop()
            if i < len(edges[v]):
                work.append((v, i + 1))
                w = edges[v][i]
                if index[w] < 0:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on[w] = True
                    work.append((w, 0))
                elif on[w]:
                    low[v] = min(low[v], index[w])
                continue
            if work:
                parent = work[-1][0]
                low[parent] = min(low[parent], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop()
                    on[w] = False
                    comp.append(w)
                    if w == v:
                        break
                out.append(sorted(comp))
    return out


@dataclass(frozen=True)
class _Block:
    rows: np.ndarray  # system rows of the block
    cols: np.ndarray  # unknown positions solved by it
    diag: tuple[np.ndarray, np.ndarray, np.ndarray]  # local row, local col, value index
    deps: np.ndarray  # unknown positions of earlier blocks its rows use
    off: tuple[np.ndarray, np.ndarray, np.ndarray]  # local row, dep position, value index


class _Group:
    """Blocks of one dependency level and one size ``kb``, solved as one stacked batch:
    rows (nb, kb) of the system, cols (nb, kb) unknown positions, deps (nb, d) unknown
    positions their rows use (padded with the zero column ``k``), and the scatter maps of
    the Jacobian values into the diagonal blocks (nb, kb, kb) and couplings (nb, kb, d)."""

    def __init__(self, blocks: list[_Block], k: int) -> None:
        nb, kb = len(blocks), blocks[0].cols.size
        self.size, self.kb = nb, kb
        self.square = all(b.rows.size == kb for b in blocks)
        self.rows = np.array([b.rows for b in blocks], dtype=int).reshape(nb, -1)
        self.cols = np.array([b.cols for b in blocks], dtype=int).reshape(nb, kb)
        d = max(b.deps.size for b in blocks)
        self.deps = np.full((nb, d), k, dtype=int)
        flat, vi, cflat, cvi = [], [], [], []
        for j, b in enumerate(blocks):
            self.deps[j, : b.deps.size] = b.deps
            li, lj, v = b.diag
            flat.append((j * kb + li) * kb + lj)
            vi.append(v)
            oi, oj, ov = b.off
            cflat.append((j * kb + oi) * d + oj)
            cvi.append(ov)
        self._diag = (np.concatenate(flat).astype(int), np.concatenate(vi).astype(int))
        self._off = (np.concatenate(cflat).astype(int), np.concatenate(cvi).astype(int))
        self.d = d

    def matrices(self, vals: np.ndarray) -> np.ndarray:
        """The diagonal blocks (N, nb, kb, kb) from the Jacobian values (N, nnz)."""
        n = vals.shape[0]
        a = np.zeros((n, self.size * self.kb * self.kb))
        a[:, self._diag[0]] = vals[:, self._diag[1]]
        return a.reshape(n, self.size, self.kb, self.kb)

    def coupling(self, vals: np.ndarray) -> np.ndarray:
        """The blocks' columns on earlier unknowns (N, nb, kb, d)."""
        n = vals.shape[0]
        c = np.zeros((n, self.size * self.kb * self.d))
        c[:, self._off[0]] = vals[:, self._off[1]]
        return c.reshape(n, self.size, self.kb, self.d)


def _groups(blocks: list[_Block], k: int) -> list[_Group]:
    """The blocks grouped by dependency level (a block's level is one more than its
    deepest dependency's) and size, in an order that solves dependencies first."""
    level_of_col = np.zeros(k, dtype=int)
    keys: dict[tuple[int, int, bool], list[_Block]] = {}
    for b in blocks:
        level = int(level_of_col[b.deps].max()) + 1 if b.deps.size else 0
        level_of_col[b.cols] = level
        keys.setdefault((level, b.cols.size, b.rows.size == b.cols.size), []).append(b)
    return [_Group(keys[key], k) for key in sorted(keys)]


class BlockLinear:
    """Solves ``J_u X = B`` for Jacobians given as values at a fixed ``pattern`` (nnz, 2)
    of (row, coordinate), batched over N; ``unknown``/``driving`` are coordinate indices
    and ``scale`` (n,) the column scales (as the dense solver's)."""

    def __init__(self, pattern: np.ndarray, m: int, unknown: np.ndarray,
                 driving: np.ndarray, scale: np.ndarray) -> None:
        self.m = m
        self.unknown = np.asarray(unknown, dtype=int)
        self.driving = np.asarray(driving, dtype=int)
        self.su = np.asarray(scale, dtype=float)[self.unknown]
        upos = {int(c): k for k, c in enumerate(self.unknown)}
        dpos = {int(c): k for k, c in enumerate(self.driving)}
        per_row: list[list[tuple[int, int]]] = [[] for _ in range(m)]  # (unknown pos, vidx)
        drv: list[tuple[int, int, int]] = []
        for v, (r, c) in enumerate(pattern.tolist()):
            if c in upos:
                per_row[r].append((upos[c], v))
            elif c in dpos:
                drv.append((r, dpos[c], v))
        self.blocks = self._blocks(per_row)
        self.groups = _groups(self.blocks, self.unknown.size)
        d = np.array(drv, dtype=int).reshape(-1, 3)
        self._drv = (d[:, 0], d[:, 1], d[:, 2])

    def _blocks(self, per_row: list[list[tuple[int, int]]]) -> list[_Block]:
        k = self.unknown.size
        adj = [sorted({c for c, _ in entries}) for entries in per_row]
        match = _matching(adj, k) if k == self.m else None
        if match is None:  # structurally singular: one dense block
            groups = [list(range(self.m))]
            col_of = list(range(k))
        else:
            row_of_col = {c: r for r, c in enumerate(match)}
            edges = [sorted({row_of_col[c] for c in adj[r] if c != match[r]})
                     for r in range(self.m)]
            groups = _components(edges)
            col_of = match
        out = []
        solved: set[int] = set()
        for rows in groups:
            cols = sorted(col_of[r] for r in rows) if match is not None else list(range(k))
            local_r = {r: i for i, r in enumerate(rows)}
            local_c = {c: j for j, c in enumerate(cols)}
            diag, off = [], []
            for r in rows:
                for c, v in per_row[r]:
                    if c in local_c:
                        diag.append((local_r[r], local_c[c], v))
                    else:
                        off.append((local_r[r], c, v))
            deps = sorted({c for _, c, _ in off})
            dep_pos = {c: j for j, c in enumerate(deps)}
            dg = np.array(diag, dtype=int).reshape(-1, 3)
            of = np.array([(i, dep_pos[c], v) for i, c, v in off], dtype=int).reshape(-1, 3)
            out.append(_Block(np.array(rows), np.array(cols), (dg[:, 0], dg[:, 1], dg[:, 2]),
                              np.array(deps, dtype=int), (of[:, 0], of[:, 1], of[:, 2])))
            solved |= set(cols)
        return out

    def solve(self, vals: np.ndarray, rhs: np.ndarray) -> np.ndarray:
        """X (N, k, q) with ``J_u X = rhs``, rhs (N, m, q), by block forward substitution:
        the blocks of one dependency level and size are solved as one stacked batch."""
        n, _, q = rhs.shape
        k = self.unknown.size
        x = np.zeros((n, k + 1, q))  # the last column stays 0: padding of the groups' deps
        for g in self.groups:
            r = rhs[:, g.rows, :]  # (N, nb, kb, q)
            if g.deps.size:
                r = r - g.coupling(vals) @ x[:, g.deps, :]
            a = g.matrices(vals)
            if g.kb <= CRAMER_MAX and g.square:  # closed form, singular rows by LAPACK
                nb, kb = g.size, g.kb
                out = small_solve(a.reshape(n * nb, kb, kb), r.reshape(n * nb, kb, q))
                x[:, g.cols, :] = out.reshape(n, nb, kb, q)
                continue
            try:
                out = np.linalg.solve(a, r)
                ok = bool(np.all(np.isfinite(out)))
            except np.linalg.LinAlgError:
                ok = False
            if not ok:  # some block is singular somewhere: block by block, as one
                out = np.stack([_solve_many(a[:, j], r[:, j]) for j in range(g.size)], 1)
            x[:, g.cols, :] = out
        return x[:, :k, :]

    def newton_step(self, vals: np.ndarray, f: np.ndarray) -> np.ndarray:
        """The scaled Newton step ``y`` (N, k): ``J_u (y * scale) = -f``."""
        return self.solve(vals, -f[:, :, None])[:, :, 0] / self.su

    def gains(self, vals: np.ndarray) -> np.ndarray:
        """``G = J_u^-1 J_d`` (N, k, m): the tangent is ``dx_u/ds = -G dd/ds``."""
        n = vals.shape[0]
        jd = np.zeros((n, self.m, self.driving.size))
        ri, di, vi = self._drv
        jd[:, ri, di] = vals[:, vi]
        if self.driving.size == 0 or self.unknown.size == 0:
            return np.zeros((n, self.unknown.size, self.driving.size))
        return self.solve(vals, jd)

    def orientation(self, vals: np.ndarray) -> np.ndarray:
        """sign(det J_u) per row (N,), up to a sign fixed by the blocks' row order: the
        product of the diagonal blocks' signs (0 where one is singular or not square)."""
        out = np.ones(vals.shape[0])
        for g in self.groups:
            if not g.square:
                return np.zeros(vals.shape[0])
            a = g.matrices(vals)
            n, nb, kb, _ = a.shape
            out = out * np.prod(small_orientation(a.reshape(n * nb, kb, kb)).reshape(n, nb),
                                axis=1)
        return out


def _solve_many(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Stacked ``a x = b`` for several right-hand sides (N, k, q)."""
    if b.shape[2] == 1:
        return stacked_solve(a, b[:, :, 0])[:, :, None]
    try:
        out = np.linalg.solve(a, b)
        if np.all(np.isfinite(out)):
            return out
    except np.linalg.LinAlgError:
        pass
    return np.linalg.pinv(a, rcond=1e-12) @ b


def motion_system(linkage, p: np.ndarray):
    """``(fn, linear)`` for solving many frames: the sparse generated system and its block
    solver for large linkages, else the dense system and one stacked solve per step.
    ``fn(x) -> (F, J)`` in the representation ``linear`` understands."""
    u, d = linkage.unknown_index, linkage.driving_index
    if u.size <= BLOCK_MIN or linkage.pose_system is None:
        return linkage.system(p), SmallLinear(u, d, linkage.col_scale)
    return (linkage.sparse_system(p),
            _block_linear(linkage))


_SOLVERS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _block_linear(linkage) -> BlockLinear:
    """The linkage's block solver (built once per linkage)."""
    solver = _SOLVERS.get(linkage)
    if solver is None:
        solver = _SOLVERS[linkage] = BlockLinear(
            linkage.sparse_pattern, len(linkage.unknown_index), linkage.unknown_index,
            linkage.driving_index, linkage.col_scale)
    return solver
