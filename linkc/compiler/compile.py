"""Compile a resolved model into a :class:`~linkc.compiler.model.Linkage`.

Steps (the manual's ``DefineKinematicPair`` for loop-closing pairs, done for all loops):
1. kinematic graph and spanning tree; numeric kernels generated once;
2. assembly: move the linkage from its ``drive:`` guess into a closed placement
   (minimum-norm least squares, the manual's FindMinimum step);
3. generic configurations: random moves along the constraint manifold, re-closed;
4. per loop, in definition order: the non-redundant equations (rank increments of the
   stacked loop Jacobian, pivoted QR), the loop variables (well-conditioned columns);
5. redundancy check of the dropped equations at perturbed poses;
6. the reference state: the drivers brought back to their ``drive:`` values by
   continuation, on the assembly branch.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import sympy

from linkc.compiler import constraints as cons
from linkc.compiler.graph import build_graph
from linkc.compiler.joints import JOINT_MOTIONS, Motion, symbolic_motion
from linkc.compiler.kinematics import Factor, Kernel, LoopKernel, StepKernel
from linkc.compiler.model import ImplicitSystem, Linkage, Loop, PairInfo, State
from linkc.compiler.newton import continuation, least_squares, newton
from linkc.compiler.resolved import ResolvedModel, ResolvedPair
from linkc.compiler.transforms import rigid_inverse
from linkc.errors import CompileError, Diagnostic
from linkc.expr import as_expr

RANK_TOL = 1e-8  # relative singular-value tolerance for rank decisions
CLOSE_TOL = 1e-12  # closure tolerance (scaled residual)
N_SAMPLES = 3  # generic configurations besides the assembled one
#: a loop-variable candidate is acceptable when its conditioning is at least this fraction
#: of the best candidate's; among acceptable ones the latest in definition order wins
WELL_CONDITIONED = 0.2


def _is_identity(m: sympy.Matrix) -> bool:
    return all((m[i, j] - (1 if i == j else 0)) == 0 for i in range(4) for j in range(4))


@dataclass
class _SymFactor:
    """A tree-step factor before numbering: constant matrix or motion."""

    matrix: sympy.Matrix | None = None
    motion: Motion | None = None
    variable: str = ""
    sign: float = 1.0
    offset: sympy.Expr | None = None


def pair_factors(pair: ResolvedPair, forward: bool) -> list[_SymFactor]:
    """Factors of ``T_parent_child`` for a tree pair traversed forward (lower -> upper)
    or backward. Forward: ``M_lower · J(q + pose) · inv(M_upper)``."""
    from linkc.expr import symbol

    out: list[_SymFactor] = []
    if pair.dh is not None:
        var = pair.variables[0]
        q = symbol(var)
        pose = pair.pose.get(var, sympy.Integer(0))
        dh = pair.dh
        tail = (symbolic_motion(Motion("T", 0), dh.a) * symbolic_motion(Motion("R", 0), dh.alpha))
        if pair.type == "rotational":
            out = [
                _SymFactor(motion=Motion("R", 2), variable=var, offset=dh.theta - q + pose),
                _SymFactor(matrix=symbolic_motion(Motion("T", 2), dh.d) * tail),
            ]
        else:
            out = [
                _SymFactor(matrix=symbolic_motion(Motion("R", 2), dh.theta)),
                _SymFactor(motion=Motion("T", 2), variable=var, offset=dh.d - q + pose),
                _SymFactor(matrix=tail),
            ]
    else:
        out.append(_SymFactor(matrix=sympy.Matrix(pair.lower_marker)))
        for motion, var in zip(JOINT_MOTIONS[pair.type], pair.variables, strict=True):
            out.append(_SymFactor(motion=motion, variable=var, offset=pair.pose.get(var)))
        out.append(_SymFactor(matrix=rigid_inverse(sympy.Matrix(pair.upper_marker))))
    if not forward:
        rev: list[_SymFactor] = []
        for f in reversed(out):
            if f.matrix is not None:
                rev.append(_SymFactor(matrix=rigid_inverse(f.matrix)))
            else:
                rev.append(_SymFactor(motion=f.motion, variable=f.variable, sign=-f.sign,
                                      offset=f.offset))
        out = rev
    return [f for f in out if f.matrix is None or not _is_identity(f.matrix)]


def expand_derived(derived: dict[str, sympy.Expr]) -> dict[sympy.Symbol, sympy.Expr]:
    """Derived parameter symbol -> its expression in simple parameters only (``derived`` is
    in dependency order, so each may use the ones before it)."""
    from linkc.expr import symbol

    out: dict[sympy.Symbol, sympy.Expr] = {}
    for name, expr in derived.items():
        out[symbol(name)] = as_expr(expr).xreplace(out)
    return out


def base_pair(model: ResolvedModel) -> ResolvedPair:
    """The Base pair Ground -> Workbench carrying the placement (PlaceLinkage)."""
    return ResolvedPair(
        name="Base-0", type="fixed", variables=(), lower=model.ground, upper=model.workbench,
        lower_marker=model.placement, upper_marker=sympy.ImmutableMatrix(sympy.eye(4)),
        location=model.location_of("placement"),
    )


def compile_linkage(model: ResolvedModel) -> Linkage:
    """Compile ``model``; raises :class:`CompileError` with a located message."""
    return _Compiler(model).run()


class _Compiler:
    def __init__(self, model: ResolvedModel) -> None:
        self.model = model
        self.pairs: list[ResolvedPair] = [base_pair(model), *model.pairs]

    # ------------------------------------------------------------------ structure
    def run(self) -> Linkage:
        from linkc.expr import symbol

        m = self.model
        links = [m.ground, m.workbench]
        for pr in m.pairs:
            for ln in (pr.lower, pr.upper):
                if ln not in links:
                    links.append(ln)
        locs = [p.location for p in self.pairs]
        graph = build_graph(links, [(p.lower, p.upper) for p in self.pairs], locs)
        closing = set(graph.closing)

        # coordinates: tree-pair variables in definition order, then implicit variables
        coords: list[str] = []
        kinds: list[str] = []
        for k, pr in enumerate(self.pairs):
            if k in closing:
                continue
            motions = ([Motion("R", 2)] if pr.type == "rotational" else [Motion("T", 2)]) \
                if pr.dh is not None else list(JOINT_MOTIONS[pr.type])
            for mo, v in zip(motions, pr.variables, strict=True):
                if v in coords:  # a common variable of attached instances: one coordinate
                    if kinds[coords.index(v)] != mo.kind:
                        raise CompileError(f"the shared variable {v!r} moves a rotation in one "
                                           "pair and a translation in another", pr.location)
                    continue
                coords.append(v)
                kinds.append(mo.kind)
        for k in closing:
            shared = [v for v in self.pairs[k].variables if v in coords]
            if shared:
                raise CompileError(f"the variable {shared[0]!r} of loop-closing pair "
                                   f"{self.pairs[k].name!r} is also a tree joint variable: "
                                   "a shared (common) variable must belong to tree pairs",
                                   self.pairs[k].location)
        n_tree = len(coords)
        implicit_vars = [v for blk in m.implicit for v in blk.variables]
        coords += implicit_vars
        kinds += ["I"] * len(implicit_vars)
        cindex = {n: i for i, n in enumerate(coords)}

        # constants (parameter dependent), with derived parameters substituted
        param_syms = [symbol(n) for n in m.parameters]
        derived_full = expand_derived(m.derived)
        mats: list[sympy.Matrix] = []
        scalars: list[sympy.Expr] = []
        # the pair each constant comes from, for located errors
        const_pairs: list[int] = []
        scalar_pairs: list[int] = []

        def const(mat: sympy.Matrix, pair: int) -> int:
            mats.append(sympy.Matrix(mat).xreplace(derived_full))
            const_pairs.append(pair)
            return len(mats) - 1

        def scalar(e: sympy.Expr | None, pair: int) -> int:
            if e is None or e == 0:
                return -1
            scalars.append(as_expr(e).xreplace(derived_full))
            scalar_pairs.append(pair)
            return len(scalars) - 1

        steps = []
        for st in graph.tree:
            facs = []
            for f in pair_factors(self.pairs[st.pair], st.forward):
                if f.matrix is not None:
                    facs.append(Factor(const=const(f.matrix, st.pair)))
                else:
                    facs.append(Factor(motion=f.motion, coord=cindex[f.variable], sign=f.sign,
                                       offset=scalar(f.offset, st.pair)))
            steps.append(StepKernel(st.parent, st.child, tuple(facs)))
        loop_kernels = []
        for k in graph.closing:
            pr = self.pairs[k]
            if pr.dh is not None:
                raise CompileError(
                    f"pair {pr.name!r} closes a loop; Denavit-Hartenberg pairs can only be "
                    "open (tree) pairs: give it joint markers instead", pr.location)
            loop_kernels.append(LoopKernel(graph.edges[k].lower, graph.edges[k].upper,
                                           const(pr.lower_marker, k), const(pr.upper_marker, k)))

        allowed = set(param_syms)
        for i, mat in enumerate(mats + [sympy.Matrix([s]) for s in scalars]):
            extra = {s for s in mat.free_symbols if s not in allowed}
            if extra:
                names = ", ".join(sorted(str(s) for s in extra))
                pair = (const_pairs + scalar_pairs)[i]
                raise CompileError(f"a marker or offset of pair {self.pairs[pair].name!r} uses "
                                   f"{names}, which is not a simple or derived parameter",
                                   self.pairs[pair].location)
        fn = sympy.lambdify(param_syms, [*mats, sympy.Matrix(scalars or [0])], modules="numpy",
                            cse=True)

        def constants_fn(p: np.ndarray) -> tuple[list[np.ndarray], list[float]]:
            out = fn(*p)
            ms = [np.asarray(a, dtype=float) for a in out[:-1]]
            sc = list(np.asarray(out[-1], dtype=float).ravel())
            return ms, sc

        kernel = Kernel(len(links), n_tree, tuple(steps), tuple(loop_kernels), constants_fn)
        #: structural pattern of the constants: the value where it does not depend on the
        #: parameters, NaN where it does (for the generated pose system)
        structure = [np.array([[float(e) if not e.free_symbols else np.nan for e in row]
                               for row in mat.tolist()]) for mat in mats]
        p0 = self._parameter_values(param_syms)
        self._check_rigid(kernel, p0, const_pairs)
        mats_num, _ = kernel.constants(p0)
        scale = max([float(np.linalg.norm(a[:3, 3])) for a in mats_num] + [0.0])
        length_scale = scale if scale > 0 else 1.0

        implicit = self._implicit(coords, n_tree, param_syms, derived_full)
        pair_infos = self._pair_infos(closing, p0, param_syms, derived_full)
        linkage = self._solve_structure(
            graph=graph, links=links, coords=coords, kinds=kinds, n_tree=n_tree, kernel=kernel,
            implicit=implicit, p0=p0, length_scale=length_scale, pair_infos=pair_infos,
        )
        return replace(linkage, pose_system=_pose_system(linkage, structure, len(scalars)))

    def _parameter_values(self, syms: list[sympy.Symbol]) -> np.ndarray:
        vals: dict[sympy.Symbol, float] = {}
        for s, (name, expr) in zip(syms, self.model.parameters.items(), strict=True):
            e = as_expr(expr).xreplace(vals)
            if e.free_symbols:
                raise CompileError(f"parameter {name!r} must have a numeric value",
                                   self.model.location_of(f"parameters.{name}"))
            vals[s] = float(e)
        return np.array([vals[s] for s in syms], dtype=float)

    def _check_rigid(self, kernel: Kernel, p0: np.ndarray, const_pairs: list[int]) -> None:
        mats, _ = kernel.constants(p0)
        for a, pair in zip(mats, const_pairs, strict=True):
            r = a[:3, :3]
            if not (np.allclose(r.T @ r, np.eye(3), atol=1e-9) and np.allclose(a[3], [0, 0, 0, 1])
                    and np.linalg.det(r) > 0):
                pr = self.pairs[pair]
                what = "the placement" if pair == 0 else f"a joint marker of pair {pr.name!r}"
                raise CompileError(f"{what} is not a rigid transform (its rotation part must be "
                                   "orthonormal with determinant +1)", pr.location)

    def _implicit(self, coords, n_tree, param_syms, derived_full) -> ImplicitSystem | None:
        from linkc.expr import symbol

        m = self.model
        if not m.implicit:
            return None
        xs = [symbol(c) for c in coords]
        eqs = [as_expr(e).xreplace(derived_full) for blk in m.implicit for e in blk.equations]
        allowed = set(xs) | set(param_syms)
        for blk in m.implicit:
            for e in blk.equations:
                extra = {s for s in as_expr(e).xreplace(derived_full).free_symbols
                         if s not in allowed}
                if extra:
                    names = ", ".join(sorted(map(str, extra)))
                    raise CompileError(f"implicit equation uses {names}: only parameters, tree "
                                       "joint variables and implicit variables may appear "
                                       "(not the variables of loop-closing pairs)", blk.location)
        jac = sympy.Matrix(eqs).jacobian(xs)
        f_fn = sympy.lambdify([*xs, *param_syms], eqs, modules="numpy", cse=True)
        j_fn = sympy.lambdify([*xs, *param_syms], jac.tolist(), modules="numpy", cse=True)
        n, m_eq = len(coords), len(eqs)

        def fn(x: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            cols = [x[:, i] for i in range(n)]
            shape = x.shape[:1]
            f = np.stack([np.broadcast_to(np.asarray(v, float), shape)
                          for v in f_fn(*cols, *p)], axis=1)
            jv = j_fn(*cols, *p)
            out = np.empty((x.shape[0], m_eq, n))
            for i in range(m_eq):
                for j in range(n):
                    out[:, i, j] = np.broadcast_to(np.asarray(jv[i][j], float), shape)
            return f, out

        return ImplicitSystem(tuple(v for blk in m.implicit for v in blk.variables), tuple(eqs),
                              fn)

    def _pair_infos(self, closing, p0, param_syms, derived_full) -> list[PairInfo]:
        vals = dict(zip(param_syms, p0, strict=True))

        def num(e: sympy.Expr) -> float:
            return float(as_expr(e).xreplace(derived_full).xreplace(vals))

        out = []
        for k, pr in enumerate(self.pairs):
            out.append(PairInfo(
                name=pr.name, type=pr.type, lower=pr.lower, upper=pr.upper,
                variables=tuple(pr.variables), loop_closing=k in closing, location=pr.location,
                limits={v: (num(a), num(b)) for v, (a, b) in pr.limits.items()},
                pose={v: num(e) for v, e in pr.pose.items()},
            ))
        return out

    # ------------------------------------------------------------------ loops
    def _solve_structure(self, *, graph, links, coords, kinds, n_tree, kernel, implicit, p0,
                         length_scale, pair_infos) -> Linkage:
        m = self.model
        n = len(coords)
        cindex = {c: i for i, c in enumerate(coords)}
        col_scale = np.array([length_scale if k == "T" else 1.0 for k in kinds])
        loops_pairs = [self.pairs[k] for k in graph.closing]
        gen_rows = [cons.generated_rows(p.type, length_scale) for p in loops_pairs]
        full = [cons.full_rows(p.type, length_scale) for p in loops_pairs]
        n_impl = 0 if implicit is None else len(implicit.equations)

        def system(rows):
            def fn(x: np.ndarray):
                f, jac, _ = kernel.closure(x[:, :n_tree], p0, rows)
                if jac.shape[2] != n:
                    pad = np.zeros(jac.shape[:2] + (n,))
                    pad[:, :, :n_tree] = jac
                    jac = pad
                if implicit is not None:
                    fi, ji = implicit.fn(x, p0)
                    f = np.concatenate([fi, f], axis=1)
                    jac = np.concatenate([ji, jac], axis=1)
                return f, jac
            return fn

        # initial guess from drive:
        guess = np.zeros(n)
        pvals = dict(zip(m.parameters, p0, strict=True))
        from linkc.expr import symbol

        psub = {symbol(k): v for k, v in pvals.items()}
        for name, expr in m.drive.items():
            if name in cindex:
                guess[cindex[name]] = float(as_expr(expr).xreplace(psub))
        frozen = [v for v in m.freeze if v in cindex]
        for v in m.freeze:
            if v not in cindex:
                raise CompileError(f"cannot freeze {v!r}: it is the variable of a loop-closing "
                                   "pair", m.location_of(f"freeze.{v}"))
        free = np.array([i for i in range(n) if coords[i] not in frozen], dtype=int)

        # 2. assembly
        fn_full = system(full)
        if full or implicit is not None:
            res = least_squares(fn_full, guess[None], free, tol=CLOSE_TOL, col_scale=col_scale)
            if not res.converged[0]:
                self._assembly_error(kernel, res.x[0], p0, full, loops_pairs, n_tree, implicit)
            x0 = res.x[0]
        else:
            x0 = guess

        # 3. generic samples
        samples = [x0] + self._samples(fn_full, x0, free, col_scale)
        fn_gen = system(gen_rows)
        jacs = [fn_gen(s[None])[1][0] * col_scale for s in samples]  # (m_total, n) each

        # implicit rank
        rows_sel: list[int] = list(range(n_impl))
        unknown: list[int] = [cindex[v] for v in (implicit.variables if implicit else ())]
        if implicit is not None:
            r0 = 0
            for blk in m.implicit:
                cols = [cindex[v] for v in blk.variables]
                rr = list(range(r0, r0 + len(blk.equations)))
                rank = max(_rank(j[np.ix_(rr, cols)]) for j in jacs)
                if rank < len(blk.variables) or len(blk.equations) != len(blk.variables):
                    raise CompileError(
                        f"the implicit equations do not determine {', '.join(blk.variables)} "
                        f"({len(blk.equations)} equations, rank {rank} in those variables)",
                        blk.location)
                r0 += len(blk.equations)

        driving = [c for c in coords[:n_tree] if c not in frozen]
        loops: list[Loop] = []
        sel_rows_per_loop = []
        offset = n_impl
        for li, pr in enumerate(loops_pairs):
            g = list(range(offset, offset + len(gen_rows[li])))
            offset += len(g)
            eqs = cons.GENERATED[pr.type]
            base_rank = len(rows_sel)
            active_cols = free
            ranks = [_rank(j[np.ix_(rows_sel + g, active_cols)]) for j in jacs]
            best = int(np.argmax(ranks))
            if pr.enforce_dof is not None:
                chosen_rows = self._enforced_rows(pr, jacs[best], rows_sel, g, active_cols)
            else:
                r_k = ranks[best] - base_rank
                chosen_rows = _pick_rows(jacs[best], rows_sel, g, active_cols, r_k)
            r_k = len(chosen_rows)
            new_rows = rows_sel + chosen_rows
            # loop variables
            loc_lv = pr.locations.get("loop_variables", pr.location)
            if pr.loop_variables:
                for v in pr.loop_variables:
                    if v not in driving:
                        why = ("frozen" if v in frozen else "already a loop variable of an "
                               "earlier loop" if v in coords else "not a joint variable of a "
                               "tree pair")
                        raise CompileError(f"loop variable {v!r} is not available: {why}",
                                           loc_lv)
                cands = [cindex[v] for v in pr.loop_variables]
            else:
                cands = [cindex[v] for v in driving
                         if any(np.max(np.abs(j[np.ix_(chosen_rows, [cindex[v]])]), initial=0)
                                > 1e-9 for j in jacs)]
            if r_k > len([c for c in cands]) and not pr.loop_variables:
                raise CompileError(
                    f"negative mobility: pair {pr.name!r} imposes {r_k} independent "
                    f"constraints but only {len(cands)} driving variables can move the loop",
                    pr.location)
            picked = _pick_columns(jacs, new_rows, unknown, cands, r_k,
                                   ordered=bool(pr.loop_variables))
            if len(picked) < r_k:
                names = [coords[c] for c in cands]
                if pr.loop_variables:
                    raise CompileError(
                        f"the loop variables {', '.join(pr.loop_variables)} cannot close the loop "
                        f"of pair {pr.name!r}: it needs {r_k} independent ones and only "
                        f"{len(picked)} of them move it independently", loc_lv)
                raise CompileError(
                    f"negative mobility: pair {pr.name!r} imposes {r_k} independent constraints "
                    f"but the driving variables {', '.join(names)} can satisfy only "
                    f"{len(picked)}", pr.location)
            unknown += picked
            rows_sel = new_rows
            for c in picked:
                driving.remove(coords[c])
            lvars = tuple(coords[c] for c in picked)
            sel_local = tuple(sorted(r - g[0] for r in chosen_rows))
            sel_rows_per_loop.append(sel_local)
            loops.append(Loop(
                pair=pr.name, pair_index=graph.closing[li], joint_type=pr.type,
                equations_generated=tuple(eqs), selected=sel_local,
                dropped=tuple(i for i in range(len(eqs)) if i not in sel_local),
                redundancy_residual=0.0, loop_variables=lvars,
                closing_variables=tuple(pr.variables), location=pr.location,
            ))
            if not driving and r_k > 0 and not pr.locking:
                raise CompileError(
                    f"mobility 0: pair {pr.name!r} locks the linkage (it imposes {r_k} "
                    "independent constraints on the last driving variables); set "
                    "'locking: true' on the pair to allow a locked structure", pr.location)

        sel_rows = tuple(tuple(gen_rows[li][i] for i in sel) for li, sel in
                         enumerate(sel_rows_per_loop))
        unknown_arr = np.array(unknown, dtype=int)
        square = system([list(r) for r in sel_rows])

        # 5. redundancy check
        loops = self._check_redundancy(loops, samples, square, kernel, p0, gen_rows, n_tree,
                                       unknown_arr, free, col_scale, loops_pairs)

        # 6. reference state: drivers back to their drive: values, on the assembly branch
        target = x0.copy()
        for name, _ in m.drive.items():
            if name in cindex and cindex[name] not in unknown:
                target[cindex[name]] = guess[cindex[name]]
        x_ref = x0
        warnings: list[Diagnostic] = []
        if np.any(target != x0):
            def make(s: float):
                xs = x0 + s * (target - x0)
                return square, xs
            x_ref, reached, res_ = continuation(make, x0, unknown_arr, tol=CLOSE_TOL,
                                                col_scale=col_scale)
            if reached < 1.0:
                warnings.append(Diagnostic(
                    "the drive: values cannot be reached on the assembly branch "
                    f"(stopped at {reached:.0%} of the way); the assembled pose is used",
                    m.location_of("drive"), "warning"))
                x_ref = x0
        reference = State(np.asarray(x_ref, dtype=float), p0)
        return Linkage(
            name=m.name, path=m.path, ground=m.ground, workbench=m.workbench,
            length_unit=m.length_unit, links=tuple(links), pairs=tuple(pair_infos), graph=graph,
            parameter_names=tuple(m.parameters), derived=dict(m.derived),
            coordinates=tuple(coords), coordinate_kinds=tuple(kinds), n_tree=n_tree,
            driving_variables=tuple(driving), frozen=tuple(frozen), loops=tuple(loops),
            kernel=kernel, rows=sel_rows, implicit=implicit, reference=reference,
            length_scale=length_scale, resolved=m, warnings=tuple(warnings),
        )

    def _samples(self, fn, x0, free, col_scale) -> list[np.ndarray]:
        rng = np.random.default_rng(20030101)
        out = []
        _, jac = fn(x0[None])
        a = jac[0][:, free] * col_scale[free]
        _, sv, vt = np.linalg.svd(a) if a.size else (None, np.zeros(0), np.eye(free.size))
        rank = int(np.sum(sv > RANK_TOL * (sv[0] if sv.size else 1.0)))
        null = vt[rank:].T
        if null.shape[1] == 0:
            return out
        for _ in range(N_SAMPLES):
            d = null @ rng.standard_normal(null.shape[1])
            d /= np.linalg.norm(d)
            for h in (0.3, 0.1, 0.03):
                x = x0.copy()
                x[free] += h * d * col_scale[free]
                res = least_squares(fn, x[None], free, tol=CLOSE_TOL, col_scale=col_scale)
                if res.converged[0]:
                    out.append(res.x[0])
                    break
        return out

    def _enforced_rows(self, pr, jac, rows_sel, g, cols) -> list[int]:
        from linkc.compiler.joints import JOINT_DOF

        rot, trans = pr.enforce_dof
        jr, jt = JOINT_DOF[pr.type]
        want = {"rotation": max(0, rot - jr), "translation": max(0, trans - jt)}
        eqs = cons.GENERATED[pr.type]
        out: list[int] = []
        for group, count in want.items():
            grp = [r for r, e in zip(g, eqs, strict=True) if e.group == group]
            if count > len(grp):
                raise CompileError(
                    f"enforce_dof asks for {count} {group} equations but a {pr.type} pair "
                    f"generates {len(grp)}", pr.locations.get("enforce_dof", pr.location))
            out += _pick_rows(jac, rows_sel + out, grp, cols, count)
        return out

    def _check_redundancy(self, loops, samples, square, kernel, p0, gen_rows, n_tree, unknown,
                          free, col_scale, loops_pairs) -> list[Loop]:
        rng = np.random.default_rng(7)
        drivers = np.array([i for i in free if i not in set(unknown.tolist())], dtype=int)
        worst = np.zeros(len(loops))
        checked = False  # no sample re-closed: the dropped equations were never evaluated
        for s in samples:
            x = s.copy()
            if drivers.size:
                x[drivers] += 0.02 * rng.standard_normal(drivers.size) * col_scale[drivers]
            res = newton(square, x[None], unknown, tol=CLOSE_TOL, col_scale=col_scale)
            if not res.converged[0]:
                continue
            checked = True
            f, _, es = kernel.closure(res.x[:, :n_tree], p0, gen_rows, jacobian=False)
            r0 = 0
            for li, lp in enumerate(loops):
                vals = np.abs(f[0, r0 : r0 + len(gen_rows[li])])
                r0 += len(gen_rows[li])
                if lp.dropped:
                    worst[li] = max(worst[li], float(np.max(vals[list(lp.dropped)])))
        out = []
        for li, lp in enumerate(loops):
            if worst[li] > 1e-7 and loops_pairs[li].enforce_dof is None:
                bad = [lp.equations_generated[i].label for i in lp.dropped]
                raise CompileError(
                    f"the equations dropped as redundant for pair {lp.pair!r} ({'; '.join(bad)}) "
                    f"do not vanish when the linkage moves (residual {worst[li]:.3g}): the rank "
                    "decision at the sampled poses was wrong; check the markers or use "
                    "enforce_dof", lp.location)
            residual = float(worst[li]) if checked else None
            out.append(Loop(**{**lp.__dict__, "redundancy_residual": residual}))
        return out

    def _assembly_error(self, kernel, x, p0, full, loops_pairs, n_tree, implicit) -> None:
        f, _, _ = kernel.closure(x[None, :n_tree], p0, full, jacobian=False)
        r0 = 0
        worst, which = -1.0, 0
        for li, rows in enumerate(full):
            v = float(np.max(np.abs(f[0, r0 : r0 + len(rows)]))) if rows else 0.0
            r0 += len(rows)
            if v > worst:
                worst, which = v, li
        pr = loops_pairs[which] if loops_pairs else None
        if pr is None or worst < 1e-9:
            blk = self.model.implicit[0]
            raise CompileError("the implicit equations cannot be satisfied near the drive: "
                               "guess", blk.location)
        raise CompileError(
            f"the linkage cannot be assembled: the loop closed by pair {pr.name!r} does not "
            f"close (residual {worst * 1.0:.3g} after least squares from the drive: guess); "
            "check the parameters, the markers or the drive: values", pr.location)


def _rank(a: np.ndarray) -> int:
    if a.size == 0:
        return 0
    sv = np.linalg.svd(a, compute_uv=False)
    return int(np.sum(sv > RANK_TOL * max(sv[0], 1.0)))


def _pick_rows(jac, prev: list[int], cand: list[int], cols, count: int) -> list[int]:
    """``count`` rows of ``cand`` independent of each other and of ``prev``: greedy pivoting
    (the row with the largest component outside the span of the rows taken so far, as in
    column-pivoted QR of the transposed candidate rows)."""
    if count <= 0:
        return []
    a = jac[np.ix_(cand, cols)].astype(float)
    if prev:
        q, _ = np.linalg.qr(jac[np.ix_(prev, cols)].T)
        a = a - (a @ q) @ q.T
    chosen: list[int] = []
    for _ in range(min(count, len(cand))):
        norms = np.linalg.norm(a, axis=1)
        norms[chosen] = -1.0
        k = int(np.argmax(norms))
        chosen.append(k)
        if norms[k] > 0:
            v = a[k] / norms[k]
            a = a - np.outer(a @ v, v)
    return sorted(cand[i] for i in chosen)


def _pick_columns(jacs, rows, unknown, cands, count, *, ordered: bool) -> list[int]:
    """Choose ``count`` loop-variable columns from ``cands`` so that the selected rows are
    well conditioned in ``unknown + chosen`` at every sampled pose. ``ordered``: take the
    user's candidates in order, skipping those that do not add rank; otherwise greedily
    take the latest candidate whose smallest singular value is within WELL_CONDITIONED of the
    best one (the manual's "last first", but never an ill-conditioned or idle column)."""
    chosen: list[int] = []

    def score(cols: list[int]) -> float:
        worst = np.inf
        for j in jacs:
            a = j[np.ix_(rows, cols)]
            norm = max(np.linalg.norm(a), 1e-300)
            sv = np.linalg.svd(a / norm, compute_uv=False)
            worst = min(worst, sv[-1] if sv.size else 0.0)
        return float(worst)

    remaining = list(cands)
    while len(chosen) < count and remaining:
        if ordered:
            c = remaining.pop(0)
            if score(unknown + chosen + [c]) > 1e-6:
                chosen.append(c)
            continue
        scores = [score(unknown + chosen + [c]) for c in remaining]
        best = max(scores)
        if best <= 1e-6:
            break
        # the manual's rule (last candidates first) among the well-conditioned choices
        pick = max(i for i, s in enumerate(scores) if s >= WELL_CONDITIONED * best)
        chosen.append(remaining.pop(pick))
    return chosen


def _pose_system(linkage: Linkage, structure: list[np.ndarray], n_scalars: int):
    """The generated straight-line pose system (see :mod:`linkc.compiler.codegen`)."""
    from linkc.compiler.codegen import Generated, PoseSystem, generate_forward, generate_pose_system

    k = linkage.kernel
    m = sum(len(r) for r in linkage.rows)
    sf, bf = generate_pose_system(k.n_tree, k.steps, k.loops, linkage.rows, structure)
    ff, fb = generate_forward(k.steps, k.n_links, k.loops, structure)
    return PoseSystem(k.n_tree, m, k.n_links, len(k.loops), Generated(k.n_tree, sf, bf),
                      Generated(k.n_tree, ff, fb))
