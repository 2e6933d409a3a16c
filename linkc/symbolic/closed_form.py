"""Resolved linkages: the loop-closure equations solved in closed form (manual 2.4.2).

Structure first, templates second:

1. :mod:`linkc.symbolic.structure` splits the unknown links into independent *units* (rigid
   composites joined by pairs with unknown variables). A planar unit (every rotation axis
   parallel, every slide perpendicular to it) is solved as a chain of Assur dyads
   (:mod:`linkc.symbolic.planar`), a spherical unit (every axis through one point) as
   spherical dyads (:mod:`linkc.symbolic.spherical`); both derive the loop variables and the
   closing pairs' variables symbolically, as named intermediates, one derivation per branch
   (the dyads' assembly signs).
2. Every loop whose variables are still unknown goes to the template solver
   (:mod:`linkc.symbolic.template_loops`), in passes until no more loop can be solved: a
   loop's equations may need another loop's variables first. Every loop is tried; one that
   stays numeric gets its reason, per method tried.

Every branch of every unit is verified on random driver values against all generated closure
equations of the loops it closes (and the flipped-axis check); failing branches are reported
and never offered. The valid branches act as explicit derived variables
(``$DerivedParametersA``): :meth:`ClosedFormLinkage.solve` evaluates whole motions at once.

Branch numbering (deterministic): a combined branch ``K`` picks one valid branch per unit, in
unit order, the first unit varying slowest (``itertools.product``). Within a structural unit,
branch ``b`` is the tuple of its dyads' choices in solve order, dyad 1 varying slowest, ``+``
before ``-``. No wall-clock budget anywhere: work is bounded by sizes.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from linkc.errors import ArgumentError, Location, SolveError
from linkc.expr import as_expr

from .closed_form_units import (
    BranchCheck,
    LoopClosedForm,
    UnitClosedForm,
    condition_text,
    lambdify_program,
    structural_unit,
    template_unit,
)

if TYPE_CHECKING:
    from linkc.compiler.model import Linkage, State
    from linkc.numeric.pose import Pose

    from .templates import Template

__all__ = ["ClosedFormLinkage", "closed_form_motion", "condition_text", "lambdify_program",
           "resolve_closed_form", "wrap_angles"]

TWO_PI = 2.0 * math.pi
RESIDUAL_TOL = 1e-9
NUMBERING = ("combined branch K: one valid branch per unit, units in order, the first unit "
             "varying slowest; a planar or spherical unit's branch: its dyads' choices in "
             "solve order, dyad 1 varying slowest, + before -")


def wrap_angles(q: np.ndarray) -> np.ndarray:
    """Angles (radians) into (-pi, pi], elementwise; NaN stays NaN."""
    return q - TWO_PI * np.ceil((q - math.pi) / TWO_PI)


class ClosedFormLinkage:
    """A compiled linkage resolved in closed form: every loop's variables are explicit
    functions of the drivers and parameters, one function per branch.

    ``units`` are the accepted units (each with at least one verified branch), in evaluation
    order; ``loops`` says per loop which units solve it or why it stays numeric. ``branches``
    lists the combined branches, ``reference_branch`` the one matching the model's reference
    (assembled) state. ``available`` is False (with ``reason``) when some loop has no
    verified closed form, or the model has implicit equations: callers then fall back to the
    numeric solve.
    """

    def __init__(
        self,
        linkage: Linkage,
        *,
        templates: Sequence[Template] | None = None,
        use_base_templates: bool = True,
        excluded: Sequence[str] = (),
        samples: int = 200,
        seed: int = 0,
    ) -> None:
        self.linkage = linkage
        self.units: list[UnitClosedForm] = []
        self.rejected: list[UnitClosedForm] = []
        self.loops = [LoopClosedForm(k, lp.pair, tuple(lp.loop_variables), lp.location)
                      for k, lp in enumerate(linkage.loops)]
        self.reason: str | None = None
        self._samples, self._seed = max(1, samples), seed
        self._structural()
        self._templates(templates, use_base_templates, excluded)
        self._finish()

    # ----------------------------------------------------------------- building
    def _names(self) -> list[str]:
        lk = self.linkage
        return [*lk.parameter_names, *lk.derived, *lk.variables, *lk.coordinates]

    def _structural(self) -> None:
        from .derivation import explore, namer_for
        from .planar import PlanarPlan
        from .platform import PlatformPlan
        from .rod_rocker import RodRockerPlan
        from .sarrus import SarrusPlan
        from .spherical import SphericalPlan
        from .structure import NotSolvable, analyse, classify, reference_link

        lk = self.linkage
        st = analyse(lk)
        namer = namer_for(self._names())
        for unit in st.units:
            if not unit.unknowns:
                continue
            ref = reference_link(st, unit)
            geometry = classify(st, unit, ref)
            try:
                if geometry.kind == "planar":
                    plan = PlanarPlan(st, unit, geometry)
                elif geometry.kind == "spherical":
                    plan = SphericalPlan(st, unit)
                else:
                    plan = _spatial((PlatformPlan, RodRockerPlan, SarrusPlan), st, unit,
                                    geometry.reason)
                choices, branches = explore(plan.run, namer)
            except NotSolvable as err:
                for k in unit.loops:
                    self.loops[k].attempts.append({"method": geometry.kind, "reason": str(err)})
                continue
            except Exception as err:  # noqa: BLE001 - a solver fault must not end the command
                why = f"internal error of the {geometry.kind} solver: {type(err).__name__}: {err}"
                for k in unit.loops:
                    self.loops[k].attempts.append({"method": geometry.kind, "reason": why})
                continue
            method = getattr(plan, "method", "platform") if geometry.kind == "spatial" \
                else geometry.kind
            structure = _structure_record(st, plan, method, geometry, ref)
            angles = [lk.coordinate_kinds[lk.index[v]] == "R" if v in lk.index
                      else _closing_is_angle(lk, v) for v in (*unit.unknowns, *unit.closing)]
            u = structural_unit(len(self.units) + len(self.rejected), method,
                                unit.unknowns, unit.closing, unit.loops,
                                lk.loops[unit.loops[0]].location, angles, structure, choices,
                                branches)
            self._accept(u)

    def _templates(self, templates, use_base_templates: bool, excluded: Sequence[str]) -> None:
        from .template_loops import loop_path_variables, solve_template_loop

        lk = self.linkage
        known = {*lk.parameter_names, *lk.derived, *lk.driving_variables, *lk.frozen}
        known |= {v for u in self.units for v in u.unknowns}
        tried: set[int] = set()
        waiting: dict[int, list[str]] = {}
        progress = True
        while progress:
            progress = False
            for lc in self.loops:
                own = [v for v in lc.unknowns if v not in known]
                if not own or lc.loop in tried:
                    continue
                foreign = [v for v in loop_path_variables(lk, lc.loop)
                           if v not in known and v not in own]
                if foreign:
                    waiting[lc.loop] = foreign
                    continue
                waiting.pop(lc.loop, None)
                tried.add(lc.loop)
                solution, why = solve_template_loop(
                    lk, lc.loop, own, sorted(known), templates=templates,
                    use_base_templates=use_base_templates, excluded=excluded)
                if why is not None:
                    lc.attempts.append({"method": "template", "reason": why})
                    continue
                angles = [lk.coordinate_kinds[lk.index[v]] == "R" for v in own]
                u = template_unit(len(self.units) + len(self.rejected), lc.loop, own,
                                  lc.location, angles, solution)
                if self._accept(u):
                    known |= set(own)
                    progress = True
                else:
                    lc.attempts.append({"method": "template", "reason": _rejection(u)})
        owner = {v: lp.pair for lp in lk.loops for v in lp.loop_variables}
        for k, foreign in waiting.items():
            others = sorted({owner[v] for v in foreign if v in owner})
            self.loops[k].attempts.append({
                "method": "template",
                "reason": f"not tried: its closure also involves {', '.join(foreign)} (loop "
                          f"variables of the loops closed by {', '.join(map(repr, others))}, "
                          "which have no closed form), so it cannot be solved on its own"})

    def _accept(self, u: UnitClosedForm) -> bool:
        """Verify ``u`` against the units so far; keep it when a branch is valid."""
        u.checks = self._check(u, [*self.units, u])
        if not u.valid:
            self.rejected.append(u)
            for k in u.loops:
                if u.method != "template":
                    self.loops[k].attempts.append({"method": u.method,
                                                   "reason": _rejection(u)})
            return False
        self.units.append(u)
        u.reference = self._find_reference(u)
        return True

    def _finish(self) -> None:
        lk = self.linkage
        for u in self.units:  # with every unit present, more loops can be checked
            u.checks = self._check(u, self.units)
        for u in self.units:
            u.reference = self._find_reference(u)
        covered = {v: u.index for u in self.units if u.valid for v in u.unknowns}
        for lc in self.loops:
            lc.units = sorted({covered[v] for v in lc.unknowns if v in covered})
            lc.solved = all(v in covered for v in lc.unknowns)
            if not lc.solved:
                missing = [v for v in lc.unknowns if v not in covered]
                tried = "; ".join(f"{a['method']}: {a['reason']}" for a in lc.attempts)
                lc.reason = f"{', '.join(missing)} left numeric ({tried or 'nothing applies'})"
        if lk.implicit is not None:
            self.reason = ("the model has implicit derived parameters (implicit:), which are "
                           "solved numerically")
        else:
            first = next((lc for lc in self.loops if not lc.solved), None)
            if first is not None:
                self.reason = f"loop closed by pair {first.pair!r}: {first.reason}"

    # ----------------------------------------------------------------- structure
    @property
    def available(self) -> bool:
        return self.reason is None and all(lc.solved for lc in self.loops) and all(
            u.valid for u in self.units)

    @property
    def numeric_loops(self) -> list[LoopClosedForm]:
        """The loops left numeric."""
        return [lc for lc in self.loops if not lc.solved]

    @cached_property
    def branches(self) -> list[tuple[int, ...]]:
        """Combined branches: per unit the index into that unit's branches."""
        if not self.available:
            return []
        return list(itertools.product(*(u.valid for u in self.units)))

    @property
    def reference_branch(self) -> int | None:
        if not self.available or any(u.reference is None for u in self.units):
            return None
        return self.branches.index(tuple(u.reference for u in self.units))

    # ----------------------------------------------------------------- evaluation
    def _inputs(self, u: UnitClosedForm, x: np.ndarray, values: Mapping[str, float]) -> list:
        index = self.linkage.index
        out = []
        for sym in u.program.inputs:
            if sym.name in index and sym.name not in values:
                out.append(x[:, index[sym.name]])
            elif sym.name in values:
                out.append(values[sym.name])
            else:
                raise SolveError(f"no value for {sym.name} in the closed form of unit "
                                 f"{u.index}", u.location)
        return out

    def _evaluate_unit(self, u: UnitClosedForm, x: np.ndarray, values: Mapping[str, float],
                       branch: int) -> np.ndarray:
        """Unit ``u``'s outputs (N, k) on ``branch``: unknowns, then closing variables."""
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            rows = u.function(*self._inputs(u, x, values))
        n = x.shape[0]
        out = np.empty((n, len(u.outputs)))
        for k, value in enumerate(rows[branch]):
            out[:, k] = np.broadcast_to(np.asarray(value, dtype=float), (n,))
        for k, is_angle in enumerate(u.angles):
            if is_angle:
                out[:, k] = wrap_angles(out[:, k])
        out[np.isnan(out).any(axis=1)] = np.nan
        return out

    def _columns(self, u: UnitClosedForm) -> list[int]:
        return [self.linkage.index[v] for v in u.unknowns]

    def _constants(self, p: np.ndarray) -> dict[str, float]:
        """Simple and derived parameter values at ``p``."""
        from linkc.expr import symbol

        values = dict(zip(self.linkage.parameter_names, map(float, p), strict=True))
        subs = {symbol(k): v for k, v in values.items()}
        for name, expr in self.linkage.derived.items():
            v = float(as_expr(expr).xreplace(subs))
            values[name] = v
            subs[symbol(name)] = v
        return values

    def solve(
        self,
        drivers: Mapping[str, Any] | None = None,
        *,
        branch: int | None = None,
        parameters: Mapping[str, float] | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Coordinates ``x`` (N, n) and parameters ``p`` (P,) for driver values (scalars or
        (N,) arrays, radians / model lengths; others keep their reference values) on
        combined ``branch`` (default: the reference branch). Rows where the branch is not
        real are NaN. Vectorised over N; no Newton iteration."""
        from linkc.numeric.pose import check_values, parameter_vector

        lk = self.linkage
        if not self.available:
            raise SolveError(f"{lk.name} has no closed form: {self.reason}", Location(lk.path))
        chosen = self._branch(branch)
        drivers = dict(drivers or {})
        check_values(lk, drivers)
        p = parameter_vector(lk, parameters or {})
        arrays = {k: np.asarray(v, dtype=float) for k, v in drivers.items()}
        n = max([a.shape[0] for a in arrays.values() if a.ndim] or [1])
        x = np.repeat(lk.reference.x[None], n, axis=0)
        for name, a in arrays.items():
            x[:, lk.index[name]] = a
        values = self._constants(p)
        for u, b in zip(self.units, chosen, strict=True):
            x[:, self._columns(u)] = self._evaluate_unit(u, x, values, b)[:, : len(u.unknowns)]
        return x, p

    def _branch(self, branch: int | None) -> tuple[int, ...]:
        if branch is None:
            branch = self.reference_branch if self.reference_branch is not None else 0
        if not 0 <= branch < len(self.branches):
            raise ArgumentError(f"`branch` {branch} is out of range: {self.linkage.name} has "
                                f"{len(self.branches)} closed-form branches (0..."
                                f"{len(self.branches) - 1})")
        return self.branches[branch]

    def pose(self, values: Mapping[str, float] | None = None, *, branch: int | None = None,
             parameters: Mapping[str, float] | None = None, strict: bool = False) -> Pose:
        """One :class:`~linkc.numeric.pose.Pose` from the closed form (no Newton)."""
        from linkc.compiler.model import State
        from linkc.numeric.pose import finish_pose

        x, p = self.solve(values, branch=branch, parameters=parameters)
        if np.isnan(x[0]).any():
            raise SolveError(self._not_real_message(x[0], branch), self._failing_location(x[0]))
        return finish_pose(self.linkage, State(x[0], p), strict=strict)

    def _failing_location(self, x: np.ndarray) -> Location:
        for u in self.units:
            if np.isnan(x[self._columns(u)]).any():
                return u.location
        return Location(self.linkage.path)

    def _not_real_message(self, x: np.ndarray, branch: int | None) -> str:
        from linkc.numeric.pose import describe_values

        k = self.reference_branch if branch is None else branch
        for u in self.units:
            if np.isnan(x[self._columns(u)]).any():
                pairs = ", ".join(repr(self.linkage.loops[i].pair) for i in u.loops)
                what = ("the loop closed by pair" if len(u.loops) == 1
                        else "the loops closed by pairs")
                return (f"{what} {pairs} cannot close at "
                        f"{describe_values(self.linkage, x)} on closed-form branch {k}: "
                        "a real-solution condition of its closed form fails there "
                        "(out of reach)")
        return "the closed form is not real here"

    def link_transforms(self, x: np.ndarray, p: np.ndarray) -> np.ndarray:
        """``T_ground_link`` (N, L, 4, 4) of the states ``x`` (N, n)."""
        t, _ = self.linkage.kernel.forward(x[:, : self.linkage.n_tree], p)
        return t

    def residuals(self, x: np.ndarray, p: np.ndarray) -> np.ndarray:
        """Max closure error (N,) of every generated equation at the states ``x``."""
        return self.linkage.residual_batch(x, p)

    # ----------------------------------------------------------------- verification
    def _sample_drivers(self, n: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
        lk = self.linkage
        limits: dict[str, tuple[float, float]] = {}
        for pair in lk.pairs:
            limits.update(pair.limits)
        out = {}
        for name in lk.driving_variables:
            i = lk.index[name]
            ref = float(lk.reference.x[i])
            if name in limits:
                lo, hi = limits[name]
            elif lk.coordinate_kinds[i] == "R":
                lo, hi = -math.pi, math.pi
            else:
                lo, hi = ref - 0.5 * lk.length_scale, ref + 0.5 * lk.length_scale
            out[name] = rng.uniform(lo, hi, n)
        return out

    def _reference_of(self, w: UnitClosedForm) -> int:
        if w.reference is not None:
            return w.reference
        return w.valid[0] if w.valid else 0

    def _check(self, u: UnitClosedForm, units: list[UnitClosedForm]) -> list[BranchCheck]:
        """Every branch of ``u``, the other ``units`` on their reference branches."""
        lk = self.linkage
        rng = np.random.default_rng(self._seed + u.index)
        n = self._samples
        x = np.repeat(lk.reference.x[None], n, axis=0)
        for name, a in self._sample_drivers(n, rng).items():
            x[:, lk.index[name]] = a
        p = lk.reference.p
        values = self._constants(p)
        covered = {v for w in units for v in w.unknowns}
        checked = [k for k in u.loops if set(lk.loops[k].loop_variables) <= covered]
        out = []
        for b in range(u.n_branches):
            if b < len(u.impossible) and u.impossible[b]:
                out.append(BranchCheck(n, 0, 0, 0.0, len(checked), impossible=u.impossible[b]))
                continue
            trial = x.copy()
            mine = None
            for w in units:
                got = self._evaluate_unit(w, trial, values, b if w is u else
                                          self._reference_of(w))
                trial[:, self._columns(w)] = got[:, : len(w.unknowns)]
                if w is u:
                    mine = got
            assert mine is not None
            ok = ~np.isnan(trial).any(axis=1) & ~np.isnan(mine).any(axis=1)
            if not ok.any() or not checked:
                out.append(BranchCheck(n, int(ok.sum()), 0, 0.0, len(checked)))
                continue
            out.append(self._residual_check(u, trial[ok], mine[ok], p, checked, n))
        return out

    def _residual_check(self, u: UnitClosedForm, x: np.ndarray, mine: np.ndarray,
                        p: np.ndarray, checked: list[int], n: int) -> BranchCheck:
        from linkc.compiler.constraints import generated_rows, spurious
        from linkc.compiler.joints import joint_values_from_transform

        lk = self.linkage
        es = lk.kernel.relative_poses(x[:, : lk.n_tree], p)
        bad = np.zeros(x.shape[0], dtype=bool)
        worst = 0.0
        for k in checked:
            lp = lk.loops[k]
            rows = generated_rows(lp.joint_type, lk.length_scale)
            e = es[k]
            if rows:
                ii = np.array([r.i for r in rows], dtype=int)
                jj = np.array([r.j for r in rows], dtype=int)
                scale = np.array([r.scale for r in rows])
                target = np.array([r.target for r in rows])
                res = np.abs((e[:, ii, jj] - target) * scale).max(axis=1)
                worst = max(worst, float(res.max()))
                bad |= res > RESIDUAL_TOL
            bad |= spurious(lp.joint_type, e)
        closing_error = 0.0
        for c, name in enumerate(u.closing, start=len(u.unknowns)):
            k = next(i for i, lp in enumerate(lk.loops) if name in lp.closing_variables)
            lp = lk.loops[k]
            got = joint_values_from_transform(lp.joint_type, es[k])
            pos = lp.closing_variables.index(name)
            want = got[:, pos] - lk.pairs[lp.pair_index].pose.get(name, 0.0)
            diff = mine[:, c] - want
            if u.angles[c]:
                diff = wrap_angles(diff)
            err = np.abs(diff) / (1.0 if u.angles[c] else lk.length_scale)
            closing_error = max(closing_error, float(err.max()))
            bad |= err > RESIDUAL_TOL
        return BranchCheck(n, x.shape[0], int(bad.sum()), worst, len(checked), closing_error)

    def _find_reference(self, u: UnitClosedForm) -> int | None:
        """The valid branch of ``u`` reproducing the reference state (mod 2 pi)."""
        lk = self.linkage
        x = lk.reference.x[None].copy()
        values = self._constants(lk.reference.p)
        for w in self.units:
            if w is u:
                break
            x[:, self._columns(w)] = self._evaluate_unit(w, x, values, self._reference_of(w))[
                :, : len(w.unknowns)]
        ref = lk.reference.x[self._columns(u)]
        best, best_err = None, 1e-6
        for b in u.valid:
            got = self._evaluate_unit(u, x, values, b)[0, : len(u.unknowns)]
            diff = got - ref
            for k, is_angle in enumerate(u.angles[: len(u.unknowns)]):
                if is_angle:
                    diff[k] = wrap_angles(diff[k])
            err = float(np.max(np.abs(diff))) if diff.size else 0.0
            if np.isfinite(err) and err < best_err:
                best, best_err = b, err
        return best

    # ----------------------------------------------------------------- reporting
    def document(self) -> dict[str, Any]:
        """JSON-ready summary (top-level ``closed_form`` of ``linkc compile --closed-form``)."""
        lk = self.linkage
        return {
            "available": self.available,
            "fallback": None if self.available else "numeric",
            "reason": self.reason,
            "numeric_loops": [lc.pair for lc in self.numeric_loops],
            "units": [{"index": u.index, "method": u.method,
                       "loops": [lk.loops[k].pair for k in u.loops],
                       "unknowns": list(u.unknowns), "closing": list(u.closing),
                       "branches": u.n_branches, "valid_branches": u.valid,
                       "reference_branch": u.reference} for u in self.units],
            "branches": [{"index": k, "unit_branches": list(c)}
                         for k, c in enumerate(self.branches)],
            "reference_branch": self.reference_branch,
            "numbering": NUMBERING,
        }

    def loop_document(self, k: int) -> dict[str, Any]:
        """JSON-ready closed form of loop ``k`` (``loops[k].closed_form``)."""
        lc = self.loops[k]
        lp = self.linkage.loops[k]
        parts = []
        for u in [*self.units, *self.rejected]:
            mine = [v for v in lc.unknowns if v in u.unknowns]
            closing = [v for v in lp.closing_variables if v in u.closing]
            if not mine or (u in self.rejected and k not in u.loops):
                continue
            names = set(mine) | set(closing)
            branches = []
            for b in range(u.n_branches):
                check = u.checks[b] if b < len(u.checks) else None
                branches.append({
                    "index": b, "valid": bool(check and check.valid),
                    "reference": u.reference == b, **u.describe(b, names),
                    "verification": None if check is None else check.record(),
                    "rejected": None if check is None or check.valid else check.reason})
            parts.append({"unit": u.index, "method": u.method, "accepted": u in self.units,
                          "unknowns": mine, "closing": closing, "structure": u.structure,
                          "branches": branches})
        return {"solved": lc.solved, "unknowns": list(lc.unknowns), "reason": lc.reason,
                "attempts": lc.attempts, "parts": parts}


def _rejection(u: UnitClosedForm) -> str:
    return "no branch closes the loop: " + "; ".join(
        f"branch {b}: {c.reason}" for b, c in enumerate(u.checks))


def _closing_is_angle(linkage: Linkage, name: str) -> bool:
    from linkc.joint_types import get

    for lp in linkage.loops:
        if name in lp.closing_variables:
            return get(lp.joint_type).freedoms[lp.closing_variables.index(name)] == "R"
    return False


def _spatial(plan_classes, st, unit, why_not: str):
    """The first spatial plan that applies (a translational platform on rods, a rod on a
    rocker), or NotSolvable saying why none does."""
    from .structure import NotSolvable

    reasons = []
    for plan_class in plan_classes:
        try:
            return plan_class(st, unit)
        except NotSolvable as err:
            reasons.append(str(err))
    raise NotSolvable(f"neither planar nor spherical: {why_not}; {'; '.join(reasons)}")


def _structure_record(st, plan, method: str, geometry, ref: int) -> dict[str, Any]:
    """The structure found, JSON-ready: method, reference link, plane normal or centre (in
    the reference link's frame), dyads in solve order (or the platform and its rods)."""
    from .closed_form_units import print_expression

    names = st.linkage.links
    out: dict[str, Any] = {"method": method, "reference_link": names[ref]}
    if method == "planar":
        out["plane_normal"] = [print_expression(e) for e in plan.normal_in_reference]
    elif method == "spherical":
        t = st.link_poses[ref]
        centre = t[:3, :3].T @ (geometry.centre - t[:3, 3])
        out["centre"] = [float(f"{c:.9g}") + 0.0 for c in centre]
    if method == "platform":
        out["platform"] = plan.structure()[0]
    else:
        out["dyads"] = plan.structure()
    return out


def resolve_closed_form(linkage: Linkage, **options: Any) -> ClosedFormLinkage:
    """:class:`ClosedFormLinkage` of ``linkage`` (options as its constructor)."""
    return ClosedFormLinkage(linkage, **options)


def state_rows(x: np.ndarray, p: np.ndarray) -> list[State]:
    """States of the rows of ``x`` (N, n) at parameters ``p``."""
    from linkc.compiler.model import State

    return [State(row, p) for row in x]


def closed_form_motion(cf: ClosedFormLinkage, spec: Any, *, branch: int | None = None,
                       allow_partial: bool = False):
    """A :class:`linkc.numeric.motion.Motion` of ``spec`` evaluated in closed form on
    ``branch`` (all frames at once). A frame where the branch is not real stops the motion:
    :class:`SolveError` naming it, or (``allow_partial``) the frames before it, with a warning."""
    from linkc.errors import Diagnostic
    from linkc.numeric.motion import Motion, describe_drivers, driver_frames

    lk = cf.linkage
    drivers, _ = driver_frames(lk, spec)
    x, p = cf.solve({n: drivers[:, k] for k, n in enumerate(lk.driving_variables)},
                    branch=branch)
    bad = np.nonzero(np.isnan(x).any(axis=1))[0]
    count = int(bad[0]) if bad.size else x.shape[0]
    warnings: list[Diagnostic] = []
    if bad.size:
        k = cf.reference_branch if branch is None else branch
        message = (f"frame {count} cannot close on closed-form branch {k} at "
                   f"{describe_drivers(lk, drivers[count])}: out of reach")
        where = cf._failing_location(x[count])
        if not allow_partial or count == 0:
            raise SolveError(message, where)
        warnings.append(Diagnostic(f"{message}; writing the {count} frames before it "
                                   "(--allow-partial)", where, "warning"))
    n = drivers.shape[0]
    times = np.linspace(0.0, spec.cycle_time, n)[:count] if n > 1 else np.zeros(1)
    return Motion(lk, spec, x[:count].copy(), p, drivers[:count].copy(), times,
                  not bad.size, tuple(warnings))
