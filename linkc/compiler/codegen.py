"""Straight-line code for the pose system of one linkage, generated once at compile time.

The generic :class:`~linkc.compiler.kinematics.Kernel` composes 4x4 numpy matrices step by
step, which costs a numpy call per factor. For posing, the compiler unrolls the same
computation into scalar assignments instead: tree coordinates ``x[k]``, the flattened
constant matrices ``c[16*m + 4*i + j]`` (only entries that depend on parameters are read;
structural zeros and ones of markers and elementary motions vanish at generation time) and
the joint offsets ``s[k]``. The same source runs on floats (``math``, one pose) and on numpy
arrays (a batch of poses).

The residual rows and the analytic Jacobian are the kernel's (twists of each elementary
motion in Ground, scaled by the motion's coefficient):

- orientation entry ``E[i, j] = RA[:, i] · RB[:, j]``: ``dE = s · w · (RB[:, j] x RA[:, i])``
- position entry ``E[i, 3] = RA[:, i] · (pB - pA)``: ``dE = s · RA[:, i] · (v + w x pB)``

with ``s = [motion on the upper path] - [motion on the lower path]``.

The generated source contains only generated identifiers and numbers written by ``repr``
(never user text); it is compiled with ``compile`` and bound with ``types.FunctionType``.
"""

from __future__ import annotations

import marshal
import math
import re
import types
from collections.abc import Callable, Sequence

import numpy as np

from linkc.compiler.kinematics import ClosureRow, LoopKernel, StepKernel

Value = float | str  # a number known at generation time, or an identifier
Frame = tuple[list[list[Value]], list[Value]]  # (R 3x3, p 3)


def _num(v: float) -> str:
    return repr(float(v)) if v >= 0 else f"({float(v)!r})"


class _Emitter:
    """Collects assignments ``tN = expr``, folding zeros, ones, numbers and negations
    (``a*(-b)`` is written ``- a*b``: IEEE negation is exact, so the values are the same bit
    for bit) and reusing an assignment already emitted with the same text."""

    def __init__(self) -> None:
        self.lines: list[str] = []
        self._named: dict[str, str] = {}  # expression text -> its temporary
        self._negated: dict[str, str] = {}  # temporary ``- a`` -> a

    def temp(self, expr: str) -> str:
        if expr in self._named:
            return self._named[expr]
        name = f"t{len(self.lines)}"
        self.lines.append(f"    {name} = {expr}")
        self._named[expr] = name
        return name

    def _plain(self, v: str) -> tuple[str, float]:
        """``(identifier, sign)`` with ``v = sign * identifier`` and no negation left."""
        return (self._negated[v], -1.0) if v in self._negated else (v, 1.0)

    def lin(self, terms: Sequence[tuple[Value, Value]], const: Value = 0.0) -> Value:
        """``const + sum(a * b)`` as one assignment (or a number / identifier)."""
        total = 0.0
        parts: list[str] = []
        items = list(terms) + [(const, 1.0)]
        for a, b in items:
            if isinstance(a, float) and isinstance(b, float):
                total += a * b
                continue
            if (isinstance(a, float) and a == 0.0) or (isinstance(b, float) and b == 0.0):
                continue
            if isinstance(a, float):
                a, b = b, a
            a, sign = self._plain(a)  # a is an identifier now
            if isinstance(b, float):
                b *= sign
                if b == 1.0:
                    parts.append(f"+ {a}")
                elif b == -1.0:
                    parts.append(f"- {a}")
                else:
                    parts.append(f"+ {_num(b)}*{a}")
            else:
                b, sign_b = self._plain(b)
                parts.append(f"{'+' if sign * sign_b > 0 else '-'} {a}*{b}")
        if not parts:
            return total
        if total != 0.0:
            parts.insert(0, _num(total))
        if len(parts) == 1 and "*" not in parts[0]:
            if parts[0].startswith("+ "):
                return parts[0][2:]
            name = self.temp(parts[0])
            self._negated[name] = parts[0][2:]
            return name
        text = " ".join(parts)
        text = text[2:] if text.startswith("+ ") else text
        return self.temp(text)

    def call(self, fn: str, arg: Value) -> Value:
        if isinstance(arg, float):
            return float(getattr(math, fn)(arg))
        return self.temp(f"{fn}({arg})")

    def live_lines(self, outputs: Sequence[Value]) -> list[str]:
        """The assignments the ``outputs`` depend on (dead ones dropped), in order."""
        return live_lines(self.lines, {v for v in outputs if isinstance(v, str)})


_TEMP = re.compile(r"\bt\d+\b")


def temporaries(text: str) -> set[str]:
    """The temporaries ``tN`` that generated code ``text`` reads."""
    return set(_TEMP.findall(text))


def live_lines(lines: Sequence[str], need: set[str]) -> list[str]:
    """The assignments ``    tN = expr`` of ``lines`` that the temporaries ``need`` depend
    on (dead ones dropped), in order."""
    need = set(need)
    kept: list[str] = []
    for line in reversed(lines):
        name, expr = line.strip().split(" = ", 1)
        if name in need:
            kept.append(line)
            need.update(_TEMP.findall(expr))
    return kept[::-1]


def _const(structure: np.ndarray, m: int) -> Frame:
    def entry(i: int, j: int) -> Value:
        v = structure[i, j]
        return f"c[{16 * m + 4 * i + j}]" if np.isnan(v) else float(v)

    return [[entry(i, j) for j in range(3)] for i in range(3)], [entry(i, 3) for i in range(3)]


def _mul(em: _Emitter, a: Frame, b: Frame) -> Frame:
    ra, pa = a
    rb, pb = b
    r = [[em.lin([(ra[i][k], rb[k][j]) for k in range(3)]) for j in range(3)] for i in range(3)]
    p = [em.lin([(ra[i][k], pb[k]) for k in range(3)], pa[i]) for i in range(3)]
    return r, p


def _cross(em: _Emitter, a: Sequence[Value], b: Sequence[Value]) -> list[Value]:
    return [
        _sub_products(em, a[1], b[2], a[2], b[1]),
        _sub_products(em, a[2], b[0], a[0], b[2]),
        _sub_products(em, a[0], b[1], a[1], b[0]),
    ]


def _neg(em: _Emitter, v: Value) -> Value:
    return -v if isinstance(v, float) else em.lin([(v, -1.0)])


def _sub_products(em: _Emitter, a: Value, b: Value, c: Value, d: Value) -> Value:
    """``a*b - c*d``."""
    return em.lin([(a, b), (c, _neg(em, d))])


def _forward(em: _Emitter, steps: Sequence[StepKernel], structure: Sequence[np.ndarray]):
    """Unrolled forward kinematics: link frames and the twist ``(coord, v, w)`` of every
    elementary motion, with the set of links each motion moves."""
    ident: Frame = ([[1.0 if i == j else 0.0 for j in range(3)] for i in range(3)],
                    [0.0, 0.0, 0.0])
    frames: dict[int, Frame] = {0: ident}
    slots: list[tuple[int, list[Value], list[Value]]] = []
    step_slots: list[list[int]] = []
    child_of: dict[int, list[int]] = {}
    for s in steps:
        child_of.setdefault(s.parent, []).append(s.child)
    for s in steps:
        cur = frames[s.parent]
        mine: list[int] = []
        for f in s.factors:
            if f.motion is None:
                cur = _mul(em, cur, _const(structure[f.const], f.const))
                continue
            # the motion by coefficient * sign * (x + offset); its twist scales alike
            gain = f.sign * f.motion.coefficient
            value = em.lin([(f"x[{f.coord}]", gain)] + ([(f"s[{f.offset}]", gain)]
                                                        if f.offset >= 0 else []))
            r, p = cur
            axis = [em.lin([(r[i][f.motion.axis], gain)]) for i in range(3)]
            if f.motion.kind == "R":
                w = axis
                v = _cross(em, p, w)
                c, sn = em.call("cos", value), em.call("sin", value)
                i, j = [(1, 2), (2, 0), (0, 1)][f.motion.axis]
                r2 = [row[:] for row in r]
                for k in range(3):
                    r2[k][i] = em.lin([(c, r[k][i]), (sn, r[k][j])])
                    r2[k][j] = em.lin([(c, r[k][j]), (sn, _neg(em, r[k][i]))])
                cur = (r2, p)
            else:
                w = [0.0, 0.0, 0.0]
                v = axis
                cur = (r, [em.lin([(value, r[k][f.motion.axis])], p[k]) for k in range(3)])
            mine.append(len(slots))
            slots.append((f.coord, v, w))
        frames[s.child] = cur
        step_slots.append(mine)
    moves: list[set[int]] = [set() for _ in slots]
    for s, mine in zip(steps, step_slots, strict=True):
        stack = [s.child]
        while stack:
            link = stack.pop()
            for m in mine:
                moves[m].add(link)
            stack.extend(child_of.get(link, []))
    return frames, slots, moves


class _EntryCache:
    """``E[i, j] = RA[:, i] · RB[:, j]``, emitted once on first use."""

    def __init__(self, em: _Emitter, cols_a, cols_b, cache: dict) -> None:
        self.em, self.cols_a, self.cols_b, self.cache = em, cols_a, cols_b, cache

    def __call__(self, i: int, j: int) -> Value:
        if (i, j) not in self.cache:
            self.cache[i, j] = self.em.lin([(self.cols_a[i][k], self.cols_b[j][k])
                                            for k in range(3)])
        return self.cache[i, j]


def _marker_frames(em: _Emitter, frames, lp: LoopKernel, structure) -> tuple[Frame, Frame]:
    a = _mul(em, frames[lp.lower], _const(structure[lp.lower_marker], lp.lower_marker))
    b = _mul(em, frames[lp.upper], _const(structure[lp.upper_marker], lp.upper_marker))
    return a, b


def _functions(em: _Emitter, outputs: Sequence[Value]) -> tuple[Callable, Callable]:
    """The emitted code compiled once, bound to ``math`` (one pose, floats) and to numpy
    (a batch of poses, arrays)."""
    lines = em.live_lines(outputs)
    body = "\n".join(lines) if lines else "    pass"
    out = ", ".join(v if isinstance(v, str) else repr(float(v)) for v in outputs)
    src = f"def kernel(x, c, s):\n{body}\n    return [{out}]\n"
    return kernel_functions(src)


def kernel_functions(src: str, fcode: types.CodeType | None = None) -> tuple[Callable, Callable]:
    """The generated ``src`` compiled (unless its function's code ``fcode`` is given),
    bound to ``math`` and to numpy; each function keeps its source as ``.source`` (a linkage
    pickles its kernels as source and code: compile cache)."""
    fcode = fcode if fcode is not None else _code(src)
    fns = types.FunctionType(fcode, dict(_MATH)), types.FunctionType(fcode, dict(_NUMPY))
    for fn in fns:
        fn.source = src  # type: ignore[attr-defined]
    return fns


def bind_function(src: str, names: dict) -> Callable:
    """The one function defined by the generated ``src``, its globals ``names`` only."""
    return types.FunctionType(_code(src), dict(names))


def _code(src: str) -> types.CodeType:
    """The code of the one function the generated ``src`` defines."""
    code = compile(src, "<linkc generated kernel>", "exec")
    return next(k for k in code.co_consts if isinstance(k, types.CodeType))


_MATH = {"cos": math.cos, "sin": math.sin}
_NUMPY = {"cos": np.cos, "sin": np.sin}


def generate_pose_system(
    n_tree: int,
    steps: Sequence[StepKernel],
    loops: Sequence[LoopKernel],
    rows: Sequence[Sequence[ClosureRow]],
    structure: Sequence[np.ndarray],
) -> tuple[Callable, Callable, np.ndarray]:
    """``(scalar_fn, batch_fn, pattern)``: the functions map ``(x, c, s)`` to ``[residual
    rows..., the Jacobian's structurally non-zero entries]``, ``pattern`` (nnz, 2) holds
    (row, tree coordinate) of those entries, row-major."""
    em = _Emitter()
    frames, slots, moves = _forward(em, steps, structure)
    residuals: list[Value] = []
    jac_rows: list[list[Value]] = []
    for lp, loop_rows in zip(loops, rows, strict=True):
        if not loop_rows:
            continue
        (ra, pa), (rb, pb) = _marker_frames(em, frames, lp, structure)
        dp = [em.lin([(pa[k], -1.0)], pb[k]) for k in range(3)]
        cols_a = [[ra[k][i] for k in range(3)] for i in range(3)]
        cols_b = [[rb[k][j] for k in range(3)] for j in range(3)]
        e_rot: dict[tuple[int, int], Value] = {}
        e_entry = _EntryCache(em, cols_a, cols_b, e_rot)

        # per motion moving this loop: sign * its twist in frame A (w_A, u_A = RA^T (v + w x pB))
        moving = []
        for m, (k, v, w) in enumerate(slots):
            sgn = (lp.upper in moves[m]) - (lp.lower in moves[m])
            if not sgn:
                continue
            sg = float(sgn)
            wxp = _cross(em, w, pb)
            u = [em.lin([(v[q], sg), (wxp[q], sg)]) for q in range(3)]
            w_a = [em.lin([(cols_a[i][q], w[q]) for q in range(3)]) for i in range(3)]
            w_a = [em.lin([(c, sg)]) for c in w_a]
            u_a = [em.lin([(cols_a[i][q], u[q]) for q in range(3)]) for i in range(3)]
            moving.append((k, w_a, u_a))
        for row in loop_rows:
            terms: list[list[tuple[Value, Value]]] = [[] for _ in range(n_tree)]
            if row.j < 3:
                e = e_entry(row.i, row.j)
                # dE[i, j] = (w_A x E[:, j])_i
                a, b = (row.i + 1) % 3, (row.i + 2) % 3
                ea, eb = e_entry(a, row.j), e_entry(b, row.j)
                for k, w_a, _u in moving:
                    terms[k] += [(w_a[a], eb), (w_a[b], _neg(em, ea))]
            else:
                e = em.lin([(cols_a[row.i][k], dp[k]) for k in range(3)])
                for k, _w, u_a in moving:
                    terms[k] += [(u_a[row.i], 1.0)]
            residuals.append(em.lin([(e, row.scale)], -row.target * row.scale))
            jac_rows.append([em.lin([(em.lin(t), row.scale)]) if t else 0.0 for t in terms])
    entries = [(r, k, e) for r, row in enumerate(jac_rows) for k, e in enumerate(row)
               if not (isinstance(e, float) and e == 0.0)]
    outputs = residuals + [e for _, _, e in entries]
    pattern = np.array([(r, k) for r, k, _ in entries], dtype=np.int64).reshape(-1, 2)
    return (*_functions(em, outputs), pattern)


def generate_forward(
    steps: Sequence[StepKernel],
    n_links: int,
    loops: Sequence[LoopKernel],
    structure: Sequence[np.ndarray],
) -> tuple[Callable, Callable]:
    """``(scalar_fn, batch_fn)`` of ``(x, c, s) ->`` link frames (12 entries per link: R
    row-major, then p) followed by each loop's relative marker pose E (12 entries)."""
    em = _Emitter()
    frames, _, _ = _forward(em, steps, structure)
    outputs: list[Value] = []
    for i in range(n_links):
        r, p = frames[i]
        outputs += [r[a][b] for a in range(3) for b in range(3)] + list(p)
    for lp in loops:
        (ra, pa), (rb, pb) = _marker_frames(em, frames, lp, structure)
        dp = [em.lin([(pa[k], -1.0)], pb[k]) for k in range(3)]
        e_r = [em.lin([(ra[k][i], rb[k][j]) for k in range(3)])
               for i in range(3) for j in range(3)]
        e_p = [em.lin([(ra[k][i], dp[k]) for k in range(3)]) for i in range(3)]
        outputs += e_r + e_p
    return _functions(em, outputs)


class Generated:
    """A generated function: ``__call__(x (N, n), consts) -> (N, outputs)``, on floats for
    one pose and numpy arrays for a batch. ``bind(mats, scalars)`` prepares ``consts``."""

    def __init__(self, n_tree: int, scalar_fn: Callable, batch_fn: Callable) -> None:
        self.n_tree = n_tree
        self._scalar, self._batch = scalar_fn, batch_fn

    def __getstate__(self) -> dict:
        state = {k: v for k, v in self.__dict__.items() if k not in ("_scalar", "_batch")}
        state["_source"] = self._scalar.source
        state["_code"] = marshal.dumps(self._scalar.__code__)  # the cache key has Python's version
        return state

    def __setstate__(self, state: dict) -> None:
        state = dict(state)
        self._scalar, self._batch = kernel_functions(state.pop("_source"),
                                                     marshal.loads(state.pop("_code")))
        self.__dict__.update(state)

    @staticmethod
    def bind(mats: list[np.ndarray], scalars: np.ndarray) -> tuple[list[float], list[float]]:
        flat = np.concatenate([np.asarray(a, float).ravel() for a in mats]).tolist() \
            if mats else []
        return flat, np.asarray(scalars, float).ravel().tolist()

    def __call__(self, x: np.ndarray, consts: tuple[list[float], list[float]]) -> np.ndarray:
        n, k = x.shape[0], self.n_tree
        c, s = consts
        if n == 1:
            return np.array(self._scalar(x[0, :k].tolist(), c, s), dtype=float)[None]
        out = self.columns(x, consts)
        arr = np.empty((len(out), n))  # row by row: contiguous copies
        for i, v in enumerate(out):
            arr[i] = v
        return arr.T


    def columns(self, x: np.ndarray, consts: tuple[list[float], list[float]]) -> list:
        """The outputs of a batch ``x`` (N, n) as the generated code returns them: one
        (N,) array per output, or a float where an output is constant."""
        c, s = consts
        return self._batch([x[:, i] for i in range(self.n_tree)], c, s)


class PoseSystem:
    """The generated pose system and forward kinematics of one linkage; ``pattern`` (nnz, 2)
    gives (row, tree coordinate) of the Jacobian's structurally non-zero entries."""

    def __init__(self, n_tree: int, m: int, n_links: int, n_loops: int, system: Generated,
                 forward: Generated, pattern: np.ndarray, links: Callable | None = None
                 ) -> None:
        self.n_tree, self.m, self.n_links, self.n_loops = n_tree, m, n_links, n_loops
        self.system, self.forward_fn, self.links = system, forward, links
        self.pattern = pattern
        self._flat = pattern[:, 0] * n_tree + pattern[:, 1]

    def evaluate_sparse(self, x: np.ndarray, consts) -> tuple[np.ndarray, np.ndarray]:
        """``(F (N, m), J values (N, nnz))`` at the pattern's entries."""
        out = self.system(x, consts)
        return out[:, : self.m], out[:, self.m :]

    def evaluate(self, x: np.ndarray, mats: list[np.ndarray] | None = None,
                 scalars: np.ndarray | None = None, *, consts=None):
        """``(F (N, m), J (N, m, n_tree))``."""
        if consts is None:
            consts = Generated.bind(mats, scalars)
        f, vals = self.evaluate_sparse(x, consts)
        n = x.shape[0]
        jac = np.zeros((n, self.m * self.n_tree))
        jac[:, self._flat] = vals
        return f, jac.reshape(n, self.m, self.n_tree)

    def links_into(self, x: np.ndarray, mats: list[np.ndarray], scalars: np.ndarray,
                   out: np.ndarray) -> np.ndarray:
        """``T_ground_link`` (N, L, 4, 4) of coordinates ``x`` (N, n) written into ``out``
        (see :mod:`linkc.compiler.links_kernel`; one pose goes through the float path)."""
        if x.shape[0] == 0:
            return out
        if x.shape[0] < 2 or self.links is None:
            out[...] = self.forward(x, mats, scalars)[0]
            return out
        return self.links(x[:, : self.n_tree], Generated.bind(mats, scalars), out)

    def loop_poses(self, x: np.ndarray, mats: list[np.ndarray],
                   scalars: np.ndarray) -> list[np.ndarray]:
        """Each loop's relative marker pose E (N, 4, 4) of coordinates ``x`` (N, n), built
        from the generated outputs without packing the link transforms."""
        if x.shape[0] < 2:
            return self.forward(x, mats, scalars)[1]
        values = self.forward_fn.columns(x, Generated.bind(mats, scalars))
        n, out = x.shape[0], []
        for i in range(self.n_loops):
            block = values[12 * (self.n_links + i): 12 * (self.n_links + i) + 12]
            e = np.zeros((n, 4, 4))
            for k in range(9):
                e[:, k // 3, k % 3] = block[k]
            for k in range(3):
                e[:, k, 3] = block[9 + k]
            e[:, 3, 3] = 1.0
            out.append(e)
        return out

    def forward(self, x: np.ndarray, mats: list[np.ndarray], scalars: np.ndarray):
        """``(T_ground_link (N, L, 4, 4), [E (N, 4, 4) per loop])``."""
        out = self.forward_fn(x, Generated.bind(mats, scalars))
        n = x.shape[0]
        blocks = out.reshape(n, self.n_links + self.n_loops, 12)
        t = np.zeros((n, self.n_links + self.n_loops, 4, 4))
        t[:, :, :3, :3] = blocks[:, :, :9].reshape(n, -1, 3, 3)
        t[:, :, :3, 3] = blocks[:, :, 9:]
        t[:, :, 3, 3] = 1.0
        return t[:, : self.n_links], [t[:, self.n_links + i] for i in range(self.n_loops)]
