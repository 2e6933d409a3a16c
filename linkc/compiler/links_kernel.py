"""Generated batched forward kinematics: every link's ``T_ground_link`` for N configurations.

The unrolled forward kinematics of :mod:`linkc.compiler.codegen` (same emitter, same
expressions) is rendered as numpy ufunc calls that write into preallocated rows instead of
allocating a temporary per operation: each configuration is a column of a buffer
(16 L, chunk) whose rows are the row-major entries of the L link matrices, every output is
computed straight into its row (``out=``), intermediate values live in a few reused scratch
rows, and entries that do not depend on the coordinates (zeros, ones, parameter entries,
the bottom row) are written once per call. A chunk then lands in ``out`` (N, L, 4, 4) by one
transposing copy. The ufuncs perform the same operations in the same order as the Python
expression text, so the values are the same bits as the float path and
:meth:`~linkc.compiler.codegen.PoseSystem.forward`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from linkc.compiler.codegen import _TEMP, Value, _Emitter, _forward, bind_function
from linkc.compiler.kinematics import StepKernel

_UFUNCS = {"cos": np.cos, "sin": np.sin, "add": np.add, "subtract": np.subtract,
           "multiply": np.multiply, "negative": np.negative}
_SCRATCH = "r[0]"  # the product of the term being added (never holds a value between lines)


def _operand(part: str, into: str, code: list[str]) -> str:
    """The value of one term ``a`` / ``a*b`` of an emitted sum; a product is computed into
    ``into``."""
    if "*" not in part:
        return part
    a, b = part.split("*")
    code.append(f"multiply({a}, {b}, {into})")
    return into


def _ufunc_code(expr: str, dest: str) -> list[str]:
    """Statements that compute the emitted ``expr`` into ``dest`` with the operations Python
    would perform on its text, in the same order: ``- a*b + c`` is ``((-a)*b) + c`` (written
    ``-(a*b)``: IEEE negation is exact), sums from the left."""
    if expr.startswith(("cos(", "sin(")):
        return [f"{expr[:-1]}, {dest})"]
    tokens = expr.replace(" - ", " \0- ").replace(" + ", " \0+ ").split(" \0")
    first, rest = tokens[0], tokens[1:]
    code: list[str] = []
    if first.startswith("- "):
        acc = _operand(first[2:], dest, code)
        code.append(f"negative({acc}, {dest})")
        acc = dest
    else:
        acc = _operand(first, dest, code)
    for token in rest:
        value = _operand(token[2:], _SCRATCH, code)
        code.append(f"{'add' if token[0] == '+' else 'subtract'}({acc}, {value}, {dest})")
        acc = dest
    if acc != dest:
        raise AssertionError(f"generated expression without an operation: {expr}")
    return code


def _constant(v: Value) -> bool:
    """A number, or a constant read straight from ``c``/``s`` (the same in every column)."""
    return isinstance(v, float) or v.startswith(("c[", "s["))


def _render(lines: list[str], entries: list[Value]) -> tuple[list[str], int]:
    """The body of the batched kernel and its number of scratch rows: outputs computed into
    their rows ``b[k]``, other temporaries into scratch rows ``r[1:]`` reused after their
    last use."""
    parsed = [line.strip().split(" = ", 1) for line in lines]
    last_use: dict[str, int] = {}
    for i, (_, expr) in enumerate(parsed):
        for name in _TEMP.findall(expr):
            last_use[name] = i
    home: dict[str, str] = {}  # temporary -> where its value lives
    for k, v in enumerate(entries):
        if isinstance(v, str) and v.startswith("t") and v not in home:
            home[v] = f"b[{k}]"
    free: list[int] = []
    n_scratch = 1
    body: list[str] = []
    for i, (name, expr) in enumerate(parsed):
        text = _TEMP.sub(lambda m: home[m.group(0)], expr)
        if name not in home:
            if not free:
                free.append(n_scratch)
                n_scratch += 1
            home[name] = f"r[{free.pop()}]"
        body += [f"    {stmt}" for stmt in _ufunc_code(text, home[name])]
        for used in set(_TEMP.findall(expr)):
            if last_use[used] == i and home[used].startswith("r["):
                free.append(int(home[used][2:-1]))
    for k, v in enumerate(entries):  # entries shared with an earlier row, or a coordinate
        if not _constant(v) and home.get(v) != f"b[{k}]":
            body.append(f"    b[{k}][...] = {home.get(v, v)}")
    return body, n_scratch


def generate_links(steps: Sequence[StepKernel], n_links: int,
                   structure: Sequence[np.ndarray]) -> LinksKernel:
    """The batched kernel of every link's ``T_ground_link`` (see the module docstring)."""
    em = _Emitter()
    frames, _, _ = _forward(em, steps, structure)
    entries: list[Value] = []
    for i in range(n_links):
        r, p = frames[i]
        entries += [v for a in range(3) for v in (*r[a], p[a])] + [0.0, 0.0, 0.0, 1.0]
    constants: list[tuple[int, str, float]] = []  # (row, "" / "c" / "s", value / index)
    for k, v in enumerate(entries):
        if _constant(v):
            constants.append((k, "", v) if isinstance(v, float)
                             else (k, v[0], float(v[2:-1])))
    body, n_scratch = _render(em.live_lines(entries), entries)
    return LinksKernel(n_links, n_scratch, constants,
                       "def links(x, c, s, b, r):\n" + "\n".join(body + ["    pass"]) + "\n")


class LinksKernel:
    """``T_ground_link`` of every link for a batch of configurations (see the module
    docstring); pickles as its source text."""

    #: bytes of buffer and scratch rows per chunk: they stay in a core's cache
    CACHE_BYTES = 1 << 20

    def __init__(self, n_links: int, n_scratch: int,
                 constants: Sequence[tuple[int, str, float]], links_src: str) -> None:
        self.n_links, self.n_scratch, self.links_src = n_links, n_scratch, links_src
        self.constants = tuple(constants)
        self._links = bind_function(links_src, _UFUNCS)
        self._rows = {kind: np.array([k for k, w, _ in self.constants if w == kind], dtype=int)
                      for kind in ("", "c", "s")}
        self._values = {kind: np.array([v for _, w, v in self.constants if w == kind])
                        for kind in ("", "c", "s")}

    def __reduce__(self):
        return LinksKernel, (self.n_links, self.n_scratch, self.constants, self.links_src)

    def _init(self, c: list[float], s: list[float], buf: np.ndarray) -> None:
        """The rows that do not depend on the coordinates: numbers, entries of ``c``/``s``."""
        buf[self._rows[""]] = self._values[""][:, None]
        for kind, values in (("c", c), ("s", s)):
            if self._rows[kind].size:
                picked = np.asarray(values, dtype=float)[self._values[kind].astype(int)]
                buf[self._rows[kind]] = picked[:, None]

    def chunk(self, n: int) -> int:
        """Configurations per chunk for a batch of ``n``."""
        rows = 16 * self.n_links + self.n_scratch
        return max(1, min(n, max(256, self.CACHE_BYTES // (8 * rows))))

    def __call__(self, x: np.ndarray, consts: tuple[list[float], list[float]],
                 out: np.ndarray) -> np.ndarray:
        """Fill ``out`` (N, L, 4, 4) from the tree coordinates ``x`` (N, n_tree)."""
        c, s = consts
        n = x.shape[0]
        chunk = self.chunk(n)
        buf = np.empty((16 * self.n_links, chunk))
        scratch = np.empty((self.n_scratch, chunk))
        self._init(c, s, buf)
        full = (list(buf), list(scratch))  # row views, made once
        for start in range(0, n, chunk):
            m = min(n, start + chunk) - start
            rows = full if m == chunk else (list(buf[:, :m]), list(scratch[:, :m]))
            cols = x[start:start + m].T.copy()  # (n_tree, m): contiguous coordinate rows
            self._links(list(cols), c, s, *rows)
            out[start:start + m] = buf[:, :m].T.reshape(m, self.n_links, 4, 4)
        return out
