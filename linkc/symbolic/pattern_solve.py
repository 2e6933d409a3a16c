"""Automated template pattern solving (PatternSolve + AppendTemplateSolution, manual 6.2).

The loop: normal-form every equation with respect to the current unknowns, find every template
match, choose the best (not needing excluded symbols, fewest unknowns left in its equations'
coefficients, simplest solution), treat the solved unknowns as known, repeat until every
unknown is expressed, nothing matches or the step budget is spent (a count of attempted
template bindings, never seconds: the same equations give the same result on any machine).
Branches combine as ``AppendTemplateSolution`` does: every branch so far times every branch
of the new step. Solutions are kept sequential (a step's expressions use earlier unknowns as
symbols, as the manual does without ``SubstituteSolution``), which keeps them small.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field

import sympy as sp

from .normal_form import (
    Monomial,
    NormalForm,
    NotPolynomial,
    PolyEquation,
    detect_angles,
    normal_form,
    polynomial_equation,
    to_trig,
    trig_pair,
)
from .templates import PatternEquation, Template, base_templates


@dataclass(frozen=True)
class Condition:
    """A condition of a step: ``kind`` "real" means ``expr >= 0`` for a real solution,
    "nonzero" means ``expr != 0`` (otherwise the step is degenerate, e.g. sin q5 = 0)."""

    kind: str
    expr: sp.Expr
    template: str

    @property
    def relation(self) -> sp.Basic:
        return sp.Ge(self.expr, 0) if self.kind == "real" else sp.Ne(self.expr, 0)

    def __str__(self) -> str:
        return f"{self.expr} {'>=' if self.kind == 'real' else '!='} 0"


@dataclass(frozen=True, eq=False)
class Match:
    """A template matched on equations: the assignment of its variables and bound parameters."""

    template: Template
    assignment: dict[sp.Symbol, sp.Symbol]
    equations: tuple[int, ...]
    binding: dict[sp.Symbol, sp.Expr]
    cost: int
    uses_excluded: bool

    @property
    def unknowns(self) -> tuple[sp.Symbol, ...]:
        return tuple(self.assignment[v] for v in self.template.variables)


@dataclass(frozen=True, eq=False)
class Step:
    """One chosen match, in compact form: ``coefficients`` are fresh symbols standing for the
    bound template parameters (expressions of targets, parameters and earlier unknowns);
    ``branches`` and ``conditions`` use them. :meth:`expand` substitutes them back."""

    template: str
    unknowns: tuple[sp.Symbol, ...]
    coefficients: tuple[tuple[sp.Symbol, sp.Expr], ...]
    branches: tuple[tuple[tuple[sp.Symbol, sp.Expr], ...], ...]
    conditions: tuple[Condition, ...]
    equations: tuple[int, ...]
    note: str = ""  # what the step solves, for people (subproblem steps)

    def expand(self, expr: sp.Expr) -> sp.Expr:
        """``expr`` with the coefficient symbols replaced by their expressions (unevaluated)."""
        with sp.evaluate(False):
            return expr.xreplace(dict(self.coefficients))

    def expanded_conditions(self) -> tuple[Condition, ...]:
        return tuple(Condition(c.kind, self.expand(c.expr), c.template) for c in self.conditions)


@dataclass(frozen=True, eq=False)
class Branch:
    """One solution branch: ordered ``values`` (unknown -> expression of targets, parameters and
    earlier unknowns), the template used per step and the conditions of every step."""

    values: dict[sp.Symbol, sp.Expr]
    templates: tuple[str, ...]
    conditions: tuple[Condition, ...]
    choices: tuple[int, ...]


@dataclass(eq=False)
class PatternSolution:
    """The result of :func:`pattern_solve`."""

    unknowns: tuple[sp.Symbol, ...]
    steps: list[Step]
    unsolved: dict[sp.Symbol, str]
    elapsed: float  # kept for old callers; always 0 (no wall-clock measurement)
    skipped_equations: list[tuple[int, str]] = field(default_factory=list)
    work: int = 0  # template binding attempts used

    @property
    def solved(self) -> bool:
        return not self.unsolved

    @property
    def branches(self) -> list[Branch]:
        """All branches: the product of the steps' branches (AppendTemplateSolution)."""
        expanded = [
            ([tuple((u, st.expand(e)) for u, e in br) for br in st.branches],
             st.expanded_conditions())
            for st in self.steps
        ]
        out: list[Branch] = []
        ranges = [range(len(s.branches)) for s in self.steps]
        for choice in itertools.product(*ranges):
            values: dict[sp.Symbol, sp.Expr] = {}
            conds: list[Condition] = []
            for (brs, step_conds), k in zip(expanded, choice, strict=True):
                values.update(dict(brs[k]))
                conds.extend(step_conds)
            out.append(Branch(values, tuple(s.template for s in self.steps), tuple(conds), choice))
        return out


# --- matching ---------------------------------------------------------------------------------


#: default number of template binding attempts of one :func:`pattern_solve` call
DEFAULT_BUDGET = 2_000_000


@dataclass
class Budget:
    """A deterministic work budget: ``left`` binding attempts (one template pattern against
    one equation's normal form)."""

    total: int
    left: int = -1

    def __post_init__(self) -> None:
        if self.left < 0:
            self.left = self.total

    @property
    def spent(self) -> bool:
        return self.left <= 0

    def take(self) -> bool:
        """Use one attempt; False when none is left."""
        if self.left <= 0:
            return False
        self.left -= 1
        return True

    @property
    def used(self) -> int:
        return self.total - self.left



def _map_monomial(mono: Monomial, gen_map: Mapping[sp.Symbol, sp.Symbol]) -> Monomial:
    return tuple(sorted(((gen_map[g], e) for g, e in mono), key=lambda p: p[0].name))


def _bind(
    pattern: PatternEquation,
    nf: NormalForm,
    gen_map: Mapping[sp.Symbol, sp.Symbol],
    sign: int,
    binding: dict[sp.Symbol, sp.Expr],
) -> dict[sp.Symbol, sp.Expr] | None:
    """Read the pattern's parameters off ``sign * nf``; None when structure or values differ."""
    mapped = {_map_monomial(m, gen_map): term for m, term in pattern.terms.items()}
    optional = {_map_monomial(m, gen_map) for m in pattern.optional}
    keys = set(nf.monomials)
    if not keys <= set(mapped) or not (set(mapped) - optional) <= keys:
        return None
    out = dict(binding)
    for mono, term in mapped.items():
        value = sign * nf.monomials.get(mono, sp.Integer(0))
        if term.parameter is None:
            if value != term.factor:
                return None
            continue
        if term.factor != 1:
            value = sp.expand(value / term.factor)
        known = out.get(term.parameter)
        if known is None:
            out[term.parameter] = value
        elif known != value:
            return None
    return out


def _assignments(
    pattern_vars: Sequence[sp.Symbol], involved: frozenset[sp.Symbol], fixed: Mapping
) -> Iterable[dict[sp.Symbol, sp.Symbol]]:
    """Injective maps pattern variable -> unknown, extending ``fixed``, onto ``involved``."""
    free = [v for v in pattern_vars if v not in fixed]
    used = {fixed[v] for v in pattern_vars if v in fixed}
    if not used <= involved:
        return
    rest = [u for u in sorted(involved, key=lambda s: s.name) if u not in used]
    if len(rest) != len(free):
        return
    taken = set(fixed.values())
    for perm in itertools.permutations(rest):
        if taken & set(perm):
            continue
        out = dict(fixed)
        out.update(zip(free, perm, strict=True))
        yield out


def _gen_map(template: Template, assignment: Mapping[sp.Symbol, sp.Symbol], angles) -> dict:
    out: dict[sp.Symbol, sp.Symbol] = {}
    for var, unknown in assignment.items():
        if var in template.angle_variables:
            if unknown not in angles:
                return {}
            tc, ts = trig_pair(var)
            uc, us = trig_pair(unknown)
            out[tc], out[ts] = uc, us
        else:
            if unknown in angles:
                return {}
            out[var] = unknown
    return out


def _branches_per_unknown(match: Match) -> float:
    return len(match.template.solutions) ** (1.0 / max(1, len(match.unknowns)))


def _complexity(exprs: Iterable[sp.Expr]) -> int:
    """A cheap size measure: terms of each expression plus its free symbols."""
    return sum(len(sp.Add.make_args(e)) + len(e.free_symbols) for e in exprs)


def find_matches(
    forms: Sequence[NormalForm | None],
    unknowns: Sequence[sp.Symbol],
    templates: Sequence[Template],
    angles: Sequence[sp.Symbol],
    excluded: Iterable[str] = (),
    *,
    budget: Budget | None = None,
) -> list[Match]:
    """Every template match on the normal forms (None entries are skipped), best first.
    ``budget``: binding attempts left; matching stops (deterministically) when it is spent."""
    excluded_names = set(excluded)
    unknown_set = set(unknowns)
    angle_set = set(angles)
    by_involved: dict[frozenset, list[int]] = {}
    for i, nf in enumerate(forms):
        if nf is not None and nf.involved and nf.involved <= unknown_set:
            by_involved.setdefault(nf.involved, []).append(i)
    matches: list[Match] = []
    seen: set = set()
    for template in templates:
        patterns = template.patterns
        if budget is not None and budget.spent:
            break
        for assignment, eq_idx, binding in _match_template(template, patterns, forms,
                                                           by_involved, angle_set, budget):
            key = (template.name, tuple(sorted(assignment.items(), key=str)),
                   tuple(binding.get(p) for p in template.parameters))
            if key in seen:
                continue
            seen.add(key)
            free: set[str] = set()
            for value in binding.values():
                free |= {s.name for s in value.free_symbols}
            cost = _complexity(binding.values()) // max(1, len(template.variables))
            matches.append(Match(template, assignment, eq_idx, binding, cost,
                                 bool(free & excluded_names)))
    matches.sort(key=lambda m: (m.uses_excluded, _branches_per_unknown(m), m.cost,
                                m.template.name))
    return matches


#: symbolic nonzero conditions up to this size are expanded to test for an identical zero
#: (larger ones are left to the verification: the test is bounded by size, not time)
_DEGENERACY_OPS = 200


def _degenerate(template: Template, binding: Mapping[sp.Symbol, sp.Expr]) -> bool:
    """A match whose nonzero condition vanishes identically (T6's determinant ``b f - a e``
    when its two equations are proportional): its solution divides by zero for every
    target, so it solves nothing."""
    values = {p: binding.get(p, sp.Integer(0)) for p in template.parameters}
    for expr in template.nonzero_conditions:
        value = expr.xreplace(values)
        if value.is_number:
            if value == 0:
                return True
        elif sp.count_ops(value) <= _DEGENERACY_OPS and sp.expand(value) == 0:
            return True
    return False


def _match_template(template, patterns, forms, by_involved, angle_set, budget=None):
    """Yield (assignment, equation indices, binding) for each way ``template`` matches."""

    def rec(k: int, assignment: dict, used_eqs: tuple[int, ...], binding: dict):
        if k == len(patterns):
            for p, q in template.same_magnitude:
                vp, vq = binding.get(p, sp.Integer(0)), binding.get(q, sp.Integer(0))
                if vp != vq and vp != -vq:
                    return
            if _degenerate(template, binding):
                return
            yield assignment, used_eqs, binding
            return
        pattern = patterns[k]
        signs = (1,) if len(patterns) == 1 else (1, -1)
        for involved, indices in by_involved.items():
            if len(involved) != len(pattern.variables):
                continue
            for assign in _assignments(pattern.variables, involved, assignment):
                gen_map = _gen_map(template, {v: assign[v] for v in pattern.variables},
                                   angle_set)
                if not gen_map:
                    continue
                for i in indices:
                    if i in used_eqs:
                        continue
                    for sign in signs if k > 0 else (1,):
                        if budget is not None and not budget.take():
                            return
                        bound = _bind(pattern, forms[i], gen_map, sign, binding)
                        if bound is not None:
                            yield from rec(k + 1, assign, (*used_eqs, i), bound)

    yield from rec(0, {}, (), {})


def instantiate(match: Match, angles: Sequence[sp.Symbol], index: int) -> Step:
    """The :class:`Step` of a chosen match (coefficient symbols ``_k{index}_{param}``)."""
    template = match.template
    coefficients: list[tuple[sp.Symbol, sp.Expr]] = []
    subs: dict[sp.Symbol, sp.Expr] = dict(match.assignment)
    numeric: dict[sp.Symbol, sp.Expr] = {}
    for p in template.parameters:
        value = to_trig(match.binding.get(p, sp.Integer(0)), angles)
        if value.is_number:
            subs[p] = value
            numeric[p] = value
            continue
        sym = sp.Symbol(f"_k{index}_{p.name}", real=True)
        coefficients.append((sym, value))
        subs[p] = sym
    branches = tuple(
        tuple((match.assignment[var], expr.xreplace(subs)) for var, expr in branch)
        for branch in template.solutions
    )
    conditions = [Condition("real", e.xreplace(subs), template.name)
                  for e in template.real_conditions]
    for expr in template.nonzero_conditions:
        value = expr.xreplace(subs)
        if not (value.is_number and value != 0):
            conditions.append(Condition("nonzero", value, template.name))
    return Step(template.name, match.unknowns, tuple(coefficients), branches,
                tuple(conditions), match.equations)


# --- the iteration ----------------------------------------------------------------------------


def prepare_equations(
    equations: Sequence[sp.Expr | PolyEquation],
    angles: Sequence[sp.Symbol],
    lengths: Sequence[sp.Symbol],
) -> tuple[list[PolyEquation | None], list[tuple[int, str]]]:
    """Polynomial forms of the equations (None for those that are not polynomial, with why)."""
    out: list[PolyEquation | None] = []
    skipped: list[tuple[int, str]] = []
    for i, eq in enumerate(equations):
        if isinstance(eq, PolyEquation):
            out.append(eq)
            continue
        try:
            out.append(polynomial_equation(eq, angles, lengths))
        except NotPolynomial as exc:
            out.append(None)
            skipped.append((i, str(exc)))
    return out, skipped


def _first_admissible(matches: Sequence[Match], angles: Sequence[sp.Symbol], index: int,
                      admissible: Callable[[Step], bool] | None) -> Step | None:
    """The step of the best match that ``admissible`` accepts (the best without a test)."""
    for match in matches:
        step = instantiate(match, angles, index)
        if admissible is None or admissible(step):
            return step
    return None


def pattern_solve(
    equations: Sequence[sp.Expr | PolyEquation],
    unknowns: Sequence[sp.Symbol],
    *,
    templates: Sequence[Template] | None = None,
    use_base_templates: bool = True,
    excluded: Sequence[str] = (),
    timeout: float | None = None,
    angles: Sequence[sp.Symbol] | None = None,
    budget: int = DEFAULT_BUDGET,
    admissible: Callable[[Step], bool] | None = None,
) -> PatternSolution:
    """Solve ``equations`` (each ``= 0``) for ``unknowns`` with the template solver.

    ``angles``: symbols to treat through cos/sin (default: every symbol found inside sin/cos
    of the equations); unknowns that are not angles are lengths (T12). ``excluded`` names
    symbols whose matches are used only when nothing else matches (ExcludedParameters).
    ``budget``: template binding attempts allowed (deterministic work limit); ``timeout`` is
    accepted for old callers and ignored (no wall-clock budget). ``admissible``: a test of
    each candidate step, best match first (:mod:`linkc.symbolic.reachable`: a step that
    degenerates at every reachable target is passed over).
    """
    del timeout  # ignored: derivations are bounded by ``budget``, never by time
    work = Budget(budget)
    eq_list = list(equations)
    if angles is None:
        angles = detect_angles(e.source if isinstance(e, PolyEquation) else e for e in eq_list)
    angles = tuple(angles)
    lengths = tuple(u for u in unknowns if u not in set(angles))
    polys, skipped = prepare_equations(eq_list, angles, lengths)
    library = list(templates or [])
    if use_base_templates:
        library = [*base_templates(), *library]
    remaining = list(unknowns)
    steps: list[Step] = []
    unsolved: dict[sp.Symbol, str] = {}
    while remaining:
        if work.spent:
            unsolved = {u: f"step budget of {budget} template bindings spent"
                        for u in remaining}
            break
        forms = [normal_form(p, remaining) if p is not None and not p.is_zero else None
                 for p in polys]
        matches = find_matches(forms, remaining, library, angles, excluded, budget=work)
        if not matches:
            if work.spent:
                reason = f"step budget of {budget} template bindings spent"
            else:
                reason = "no template matches an equation in the remaining unknowns"
            unsolved = {u: reason for u in remaining}
            break
        chosen = _first_admissible(matches, angles, len(steps) + 1, admissible)
        if chosen is None:
            reason = "every matching template degenerates at the reachable targets"
            unsolved = {u: reason for u in remaining}
            break
        steps.append(chosen)
        remaining = [u for u in remaining if u not in set(chosen.unknowns)]
    return PatternSolution(tuple(unknowns), steps, unsolved, 0.0, skipped, work.used)

