"""Normal form of trigonometric-polynomial equations for the template solver.

Every angle ``q`` (a symbol appearing linearly inside ``sin``/``cos``) is replaced by two
polynomial symbols ``cos(q)`` and ``sin(q)`` (sympy symbols whose *names* are those strings, so
they cannot collide with model identifiers); trigonometric functions of sums of angles are
expanded and ``sin(q)**2`` is reduced with ``sin(q)**2 + cos(q)**2 = 1``. An equation ``expr = 0``
is then a polynomial in these symbols (and in unknown lengths). The *normal form* with respect to
a set of unknowns groups that polynomial by monomials in the unknowns' symbols; the coefficients
are free of unknowns (ALGORITHMS.md "Closed form").
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from functools import lru_cache

import sympy as sp

from linkc.expr import as_expr

Monomial = tuple[tuple[sp.Symbol, int], ...]
"""A monomial as sorted ``(generator, exponent)`` pairs; ``()`` is the constant term."""


@lru_cache(maxsize=4096)
def trig_pair(angle: sp.Symbol) -> tuple[sp.Symbol, sp.Symbol]:
    """The polynomial symbols ``(cos(angle), sin(angle))`` standing for the angle's cos and sin."""
    return (
        sp.Symbol(f"cos({angle.name})", real=True),
        sp.Symbol(f"sin({angle.name})", real=True),
    )


def detect_angles(exprs: Iterable[sp.Expr]) -> tuple[sp.Symbol, ...]:
    """Symbols occurring inside ``sin``/``cos`` arguments, sorted by name."""
    found: set[sp.Symbol] = set()
    for expr in exprs:
        for f in as_expr(expr).atoms(sp.sin, sp.cos):
            found |= {s for s in f.args[0].free_symbols if isinstance(s, sp.Symbol)}
    return tuple(sorted(found, key=lambda s: s.name))


class NotPolynomial(ValueError):
    """An equation is not a polynomial in the cos/sin symbols of its angles."""


def _cos_sin_of_multiple(c: sp.Expr, s: sp.Expr, k: int) -> tuple[sp.Expr, sp.Expr]:
    """``(cos(k q), sin(k q))`` as polynomials in ``c = cos q``, ``s = sin q``; ``k`` integer."""
    if k < 0:
        ck, sk = _cos_sin_of_multiple(c, s, -k)
        return ck, -sk
    ck, sk = sp.Integer(1), sp.Integer(0)
    for _ in range(k):
        ck, sk = ck * c - sk * s, sk * c + ck * s
    return ck, sk


def _expand_trig_call(func: sp.Function, angles: frozenset[sp.Symbol]) -> sp.Expr:
    """``sin(arg)`` or ``cos(arg)`` with arg linear in angles -> polynomial in cos/sin symbols."""
    arg = sp.expand(func.args[0])
    rest, lin = arg.as_independent(*angles, as_Add=True)
    if lin == 0:
        return func
    cos_total, sin_total = sp.Integer(1), sp.Integer(0)
    coeffs = sp.Poly(lin, *sorted(angles, key=lambda s: s.name)) if lin.free_symbols else None
    if coeffs is None or coeffs.total_degree() != 1:
        raise NotPolynomial(f"argument {arg} is not linear in the angles")
    for angle in sorted(lin.free_symbols & angles, key=lambda s: s.name):
        k = lin.coeff(angle)
        if not (k.is_Integer and k != 0):
            raise NotPolynomial(f"angle {angle} has a non-integer multiple in {arg}")
        c, s = trig_pair(angle)
        ck, sk = _cos_sin_of_multiple(c, s, int(k))
        cos_total, sin_total = cos_total * ck - sin_total * sk, sin_total * ck + cos_total * sk
    if rest != 0:
        cr, sr = sp.cos(rest), sp.sin(rest)
        cos_total, sin_total = cos_total * cr - sin_total * sr, sin_total * cr + cos_total * sr
    return cos_total if isinstance(func, sp.cos) else sin_total


def to_polynomial_symbols(expr: sp.Expr, angles: Sequence[sp.Symbol]) -> sp.Expr:
    """Replace trig functions of (sums of) angles by the cos/sin symbols; not expanded."""
    angle_set = frozenset(angles)
    expr = as_expr(expr)
    calls = [f for f in expr.atoms(sp.sin, sp.cos) if f.args[0].free_symbols & angle_set]
    if not calls:
        return expr
    return expr.xreplace({f: _expand_trig_call(f, angle_set) for f in calls})


def to_trig(expr: sp.Expr, angles: Iterable[sp.Symbol]) -> sp.Expr:
    """Inverse of :func:`to_polynomial_symbols`: ``cos(q)`` symbols back to ``cos(q)`` calls."""
    mapping: dict[sp.Symbol, sp.Expr] = {}
    for q in angles:
        c, s = trig_pair(q)
        mapping[c] = sp.cos(q)
        mapping[s] = sp.sin(q)
    return as_expr(expr).xreplace(mapping)


@dataclass(frozen=True, eq=False)
class PolyEquation:
    """One equation ``expr = 0`` as a polynomial over ``gens`` (cos/sin symbols, then lengths).

    ``terms`` maps exponent tuples (aligned with ``gens``) to coefficients free of ``gens``.
    """

    source: sp.Expr
    gens: tuple[sp.Symbol, ...]
    terms: dict[tuple[int, ...], sp.Expr]
    angles: tuple[sp.Symbol, ...]
    lengths: tuple[sp.Symbol, ...]
    _cache: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def is_zero(self) -> bool:
        return not self.terms

    def as_expr(self) -> sp.Expr:
        """The (reduced) polynomial back in trig form: ``cos(q)``, ``sin(q)`` calls."""
        total = sp.Add(*(c * sp.Mul(*(g**e for g, e in zip(self.gens, m, strict=True)))
                         for m, c in self.terms.items()))
        return to_trig(total, self.angles)


def _reduce_unit_circle(
    terms: dict[tuple[int, ...], sp.Expr], pairs: Sequence[tuple[int, int]]
) -> dict[tuple[int, ...], sp.Expr]:
    """Rewrite ``s**2`` as ``1 - c**2`` for each (cos index, sin index) pair until none is left."""
    work = dict(terms)
    changed = True
    while changed:
        changed = False
        out: dict[tuple[int, ...], sp.Expr] = {}
        for mono, coef in work.items():
            hit = next(((ci, si) for ci, si in pairs if mono[si] >= 2), None)
            if hit is None:
                out[mono] = out.get(mono, 0) + coef
                continue
            changed = True
            ci, si = hit
            base = list(mono)
            base[si] -= 2
            m1 = tuple(base)
            base[ci] += 2
            m2 = tuple(base)
            out[m1] = out.get(m1, 0) + coef
            out[m2] = out.get(m2, 0) - coef
        work = {m: sp.expand(c) for m, c in out.items()}
        work = {m: c for m, c in work.items() if c != 0}
    return work


def polynomial_equation(
    expr: sp.Expr, angles: Sequence[sp.Symbol], lengths: Sequence[sp.Symbol] = ()
) -> PolyEquation:
    """``expr = 0`` as a :class:`PolyEquation`; raises :class:`NotPolynomial` when it is not one."""
    if isinstance(expr, sp.Equality):
        expr = expr.lhs - expr.rhs
    angles = tuple(angles)
    lengths = tuple(lengths)
    gens: list[sp.Symbol] = []
    for q in angles:
        gens.extend(trig_pair(q))
    gens.extend(lengths)
    poly_expr = to_polynomial_symbols(expr, angles)
    leftover = poly_expr.free_symbols & set(angles)
    if leftover:
        names = ", ".join(sorted(s.name for s in leftover))
        raise NotPolynomial(f"angle(s) {names} occur outside sin/cos")
    if not gens:
        return PolyEquation(as_expr(expr), (), {(): poly_expr} if poly_expr != 0 else {},
                            angles, lengths)
    try:
        poly = sp.Poly(poly_expr, *gens)
    except sp.PolynomialError as exc:
        raise NotPolynomial(str(exc)) from exc
    terms = {m: c for m, c in poly.as_dict(native=False).items() if c != 0}
    pairs = [(2 * i, 2 * i + 1) for i in range(len(angles))]
    if any(m[si] >= 2 for m in terms for _, si in pairs):
        terms = _reduce_unit_circle(terms, pairs)
    return PolyEquation(as_expr(expr), tuple(gens), terms, angles, lengths)


@dataclass(frozen=True, eq=False)
class NormalForm:
    """An equation grouped by monomials in the unknowns' cos/sin (and length) symbols.

    ``monomials`` maps each :data:`Monomial` to its coefficient (free of unknowns; may contain
    the cos/sin symbols of known angles). ``involved`` is the set of unknowns that occur.
    """

    equation: PolyEquation
    unknowns: tuple[sp.Symbol, ...]
    monomials: dict[Monomial, sp.Expr]
    involved: frozenset[sp.Symbol]

    def free_symbols(self) -> set[sp.Symbol]:
        out: set[sp.Symbol] = set()
        for c in self.monomials.values():
            out |= c.free_symbols
        return out


def unknown_generators(unknowns: Sequence[sp.Symbol], angles: Sequence[sp.Symbol]) -> dict:
    """Map each generator symbol of the unknowns to its unknown (cos/sin for angles)."""
    angle_set = set(angles)
    out: dict[sp.Symbol, sp.Symbol] = {}
    for u in unknowns:
        if u in angle_set:
            c, s = trig_pair(u)
            out[c] = u
            out[s] = u
        else:
            out[u] = u
    return out


def normal_form(equation: PolyEquation, unknowns: Sequence[sp.Symbol]) -> NormalForm:
    """The normal form of ``equation`` with respect to ``unknowns`` (cached per unknown set)."""
    key = frozenset(unknowns)
    cached = equation._cache.get(key)
    if cached is not None:
        return cached
    gen_to_unknown = unknown_generators(tuple(unknowns), equation.angles)
    unknown_idx = [i for i, g in enumerate(equation.gens) if g in gen_to_unknown]
    known_idx = [i for i, g in enumerate(equation.gens) if g not in gen_to_unknown]
    grouped: dict[Monomial, list[sp.Expr]] = {}
    involved: set[sp.Symbol] = set()
    for mono, coef in equation.terms.items():
        key_mono = tuple(
            sorted(
                ((equation.gens[i], mono[i]) for i in unknown_idx if mono[i]),
                key=lambda p: p[0].name,
            )
        )
        for g, _ in key_mono:
            involved.add(gen_to_unknown[g])
        known = sp.Mul(*(equation.gens[i] ** mono[i] for i in known_idx if mono[i]))
        grouped.setdefault(key_mono, []).append(coef * known)
    monomials = {m: sp.expand(sp.Add(*parts)) for m, parts in grouped.items()}
    monomials = {m: c for m, c in monomials.items() if c != 0}
    result = NormalForm(equation, tuple(unknowns), monomials, frozenset(involved))
    equation._cache[key] = result
    return result
