"""Readable closed forms: small simplifications, named intermediates, JSON listings.

What the closed-form documents (``compile --closed-form``, ``ik --json``) print of a branch:

- :func:`simplify_small` rewrites an expression into an equal, shorter one, trying a few
  cheap sympy rewrites (``cancel``, ``factor_terms``, angle sums, ``sin^2 + cos^2 = 1``,
  ``trigsimp``) on its *small* pieces only; the bounds are sizes in expression nodes, never
  seconds, so the same expression gives the same text on every machine.
- :func:`intermediates` names the long common subexpressions of a list of expressions
  (``k1, k2, ...``, with sympy's ``cse``) and inlines the short ones;
  :func:`branch_assignments` orders them with a branch's unknowns, each intermediate just
  before its first use.
- :func:`listing` turns assignments into JSON rows ``{"name", "expr"}`` in linkc syntax.
"""

from __future__ import annotations

import itertools
import math
import zlib
from collections.abc import Iterator, Mapping, Sequence
from typing import Any

import sympy as sp
from sympy.polys.polyerrors import BasePolynomialError

from linkc.errors import ExpressionError
from linkc.expr import FUNCTION_NAMES, canonical, evaluated_text, rebuilt_node, to_text

#: pieces of at most this many nodes are simplified as a whole
PIECE_NODES = 48
#: ``trigsimp`` (the costly rewrite) only on pieces of at most this many nodes
TRIGSIMP_NODES = 16
#: intermediates smaller than this many nodes are inlined
MIN_INTERMEDIATE_NODES = 12

_LANGUAGE = frozenset({"sin", "cos", "tan", "asin", "acos", "atan", "atan2", "exp", "log",
                       "Abs", "Min", "Max"})
_CACHE: dict[sp.Basic, sp.Basic] = {}
_CACHE_LIMIT = 20000


def size(expr: sp.Basic) -> int:
    """Number of nodes of the expression tree (a symbol or number counts 1)."""
    return sum(1 for _ in sp.preorder_traversal(expr))


# -- simplification ---------------------------------------------------------------------------


def simplify_small(expr: sp.Expr, piece_nodes: int = PIECE_NODES) -> sp.Expr:
    """``expr`` rewritten shorter without changing its value. Bottom-up, every sum of at most
    ``piece_nodes`` nodes is replaced by the shortest (printed length, then minus signs, then
    nodes) of a few rewrites of it that evaluate to the same numbers at seeded sample points;
    products and powers of any size get their signs moved (``-(a - b)/c`` -> ``(b - a)/c``,
    ``x/(-a - b)`` -> ``-x/(a + b)``, ``(-a + b)^2`` -> ``(a - b)^2``) when that is shorter.
    Deterministic: the bounds are node counts."""
    return _simplify(canonical(expr), piece_nodes)


def _simplify(expr: sp.Expr, piece_nodes: int) -> sp.Expr:
    if not expr.args:
        return expr
    key = (expr, piece_nodes)
    known = _CACHE.get(key)
    if known is not None:
        return known
    result = rebuilt_node(expr, [_simplify(a, piece_nodes) for a in expr.args])
    if isinstance(result, sp.Add) and size(result) <= piece_nodes:
        result = _best(result)
    elif isinstance(result, sp.Mul | sp.Pow):
        candidates = [_absorb_sign(result), _flip_denominators(result)]
        if _even_power_of_sum(result):
            candidates.append(sp.Pow(sp.Add(*(-t for t in result.base.args)), result.exp))
        result = _shortest(result, candidates)
    if len(_CACHE) >= _CACHE_LIMIT:
        _CACHE.clear()
    _CACHE[key] = result
    return result


def _best(expr: sp.Add) -> sp.Expr:
    """The shortest of the rewrites of a small sum that keep its value. Each rewrite is only
    tried where it can apply: ``cancel`` on sums with a fraction, angle sums and
    ``sin^2 + cos^2 = 1`` on sums with products or squares of sines and cosines."""
    from sympy.simplify.fu import TR10i

    tries: list[Any] = [sp.factor_terms]
    if any(_has_fraction(t) for t in expr.args):
        tries.append(sp.cancel)
    squares = any(isinstance(p, sp.Pow) and isinstance(p.base, sp.sin | sp.cos)
                  and p.exp.is_Integer and p.exp >= 2 for p in sp.preorder_traversal(expr))
    products = sum(1 for t in expr.args if len(t.atoms(sp.sin, sp.cos)) >= 2) >= 2
    if products:
        tries.append(TR10i)
    if squares:
        tries.append(_pythagoras)
        if products:
            tries.append(lambda e: TR10i(_pythagoras(e)))
    if TRIGSIMP_NODES and size(expr) <= TRIGSIMP_NODES and (squares or products):
        tries.append(sp.trigsimp)
    candidates: list[Any] = []
    for rewrite in tries:
        try:
            candidates.append(canonical(rewrite(expr)))
        except (TypeError, ValueError, ArithmeticError, RecursionError, BasePolynomialError):
            continue
    return _shortest(expr, candidates)


def _has_fraction(term: sp.Expr) -> bool:
    factors = term.args if isinstance(term, sp.Mul) else (term,)
    return any(isinstance(f, sp.Pow) and f.exp.is_negative and not f.base.is_Number
               for f in factors)


def _shortest(expr: sp.Expr, candidates: Sequence[Any]) -> sp.Expr:
    """``expr`` or the first strictly shorter candidate that is writable and keeps the value."""
    best, best_key = expr, _length(expr)
    for candidate in candidates:
        if candidate == best or not _writable(candidate, expr):
            continue
        key = _length(candidate)
        if key < best_key and _same_value(expr, candidate):
            best, best_key = candidate, key
    return best


def _length(expr: sp.Expr) -> tuple[float, float, float]:
    """Printed length, then minus signs, then nodes (the order of preference)."""
    try:
        text = evaluated_text(expr)
    except ExpressionError:
        return math.inf, math.inf, math.inf
    return len(text), text.count("-"), size(expr)


def _writable(candidate: Any, original: sp.Expr) -> bool:
    """In linkc's language, real, and in no other names than ``original``'s."""
    if not isinstance(candidate, sp.Expr) or candidate.has(sp.I, sp.zoo, sp.nan, sp.oo):
        return False
    if not candidate.free_symbols <= original.free_symbols:
        return False
    for node in sp.preorder_traversal(candidate):
        if isinstance(node, sp.Function | sp.Min | sp.Max):
            if type(node).__name__ not in _LANGUAGE:
                return False
        elif not (isinstance(node, sp.Number | sp.Symbol | sp.Add | sp.Mul | sp.Pow)
                  or node in (sp.pi, sp.E)):
            return False
    return True


def _absorb_sign(expr: sp.Expr) -> sp.Expr:
    """``-(a - b)*c`` as ``(b - a)*c``: a product with coefficient -1 and one sum among its
    factors gets the sign moved into that sum."""
    if not isinstance(expr, sp.Mul) or expr.args[0] != -1:
        return expr
    rest = expr.args[1:]
    sums = [f for f in rest if isinstance(f, sp.Add)]
    if len(sums) != 1:
        return expr
    flipped = sp.Add(*(-t for t in sums[0].args))
    return sp.Mul(*(flipped if f is sums[0] else f for f in rest))


def _flip_denominators(expr: sp.Expr) -> sp.Expr:
    """``x/(-a - b)`` as ``-x/(a + b)``: sums in a denominator whose terms all carry a minus
    are negated (an odd power moves the sign to the front, an even one loses it)."""
    factors = expr.args if isinstance(expr, sp.Mul) else (expr,)
    out, sign = [], 1
    for f in factors:
        if (isinstance(f, sp.Pow) and isinstance(f.base, sp.Add) and f.exp.is_Integer
                and f.exp < 0 and all(t.could_extract_minus_sign() for t in f.base.args)):
            out.append(sp.Pow(sp.Add(*(-t for t in f.base.args)), f.exp))
            sign *= -1 if f.exp % 2 else 1
        else:
            out.append(f)
    return sign * sp.Mul(*out)


def _even_power_of_sum(expr: sp.Expr) -> bool:
    """``(a - b)^2``-like: a sum to an even power, whose sign can be flipped."""
    return (isinstance(expr, sp.Pow) and isinstance(expr.base, sp.Add)
            and expr.exp.is_Integer and expr.exp % 2 == 0)


def _pythagoras(expr: sp.Expr) -> sp.Expr:
    """``sin(u)^2 = 1 - cos(u)^2`` (or the other way), each angle ``u`` the way that gives
    the shorter expanded result."""
    result = sp.expand(expr)
    angles = sorted({f.args[0] for f in result.atoms(sp.sin, sp.cos)}, key=sp.default_sort_key)
    for u in angles:
        s, c = sp.sin(u), sp.cos(u)
        options = [result, sp.expand(result.subs(s**2, 1 - c**2)),
                   sp.expand(result.subs(c**2, 1 - s**2))]
        result = min(options, key=lambda e: (size(e), sp.default_sort_key(e)))
    return result


def _sample_points(names: Sequence[str], count: int) -> Iterator[dict[sp.Symbol, sp.Float]]:
    """Seeded points (from the names, never Python's salted hash) in (-2, 2) per name."""
    for k in range(count):
        point = {}
        for name in names:
            h = zlib.crc32(f"{name}:{k}".encode())
            point[name] = sp.Float(-2.0 + 4.0 * (h % 1000003) / 1000003.0, 30)
        yield point


def _value(expr: sp.Expr, point: Mapping[sp.Symbol, sp.Float]) -> complex | None:
    try:
        value = complex(expr.xreplace(point).evalf(30))
    except (TypeError, ValueError, ZeroDivisionError, OverflowError):
        return None
    if not (math.isfinite(value.real) and math.isfinite(value.imag)):
        return None
    return value


def _same_value(original: sp.Expr, candidate: sp.Expr, points: int = 3) -> bool:
    """Equal (to 1e-12 relative) wherever ``original`` is real and finite, at seeded points;
    False when there is no such point."""
    symbols = sorted(original.free_symbols, key=lambda s: s.name)
    checked = 0
    for values in _sample_points([s.name for s in symbols], points):
        point = {s: values[s.name] for s in symbols}
        want = _value(original, point)
        if want is None or abs(want.imag) > 1e-12 * max(1.0, abs(want.real)):
            continue
        got = _value(candidate, point)
        if got is None or abs(got - want) > 1e-12 * max(1.0, abs(want)):
            return False
        checked += 1
    return checked > 0


# -- intermediates ----------------------------------------------------------------------------


def intermediates(
    exprs: Sequence[sp.Expr], prefix: str = "k", min_size: int = MIN_INTERMEDIATE_NODES
) -> tuple[list[tuple[sp.Symbol, sp.Expr]], list[sp.Expr]]:
    """Common subexpressions of ``exprs`` named ``{prefix}1, {prefix}2, ...`` (sympy ``cse``).

    Returns ``(assignments, reduced)``: ``assignments`` in order (each uses earlier names
    only), ``reduced`` the expressions in terms of them. Subexpressions of fewer than
    ``min_size`` nodes (counting a kept intermediate as one) are inlined again. Names skip
    those among the expressions' free symbols. Deterministic.
    """
    exprs = [canonical(e) for e in exprs]
    taken = {s.name for e in exprs for s in e.free_symbols}
    temporary = (sp.Dummy(f"cse{i}") for i in itertools.count())
    pairs, reduced = sp.cse(exprs, symbols=temporary, optimizations=None, order="canonical")
    names = _fresh_names(prefix, taken)
    inline: dict[sp.Symbol, sp.Expr] = {}
    rename: dict[sp.Symbol, sp.Symbol] = {}
    kept: list[tuple[sp.Symbol, sp.Expr]] = []
    for temp, sub in pairs:
        body = canonical(sub.xreplace(inline).xreplace(rename))
        if size(body) < min_size:
            inline[temp] = body
            continue
        name = sp.Symbol(next(names), real=True)
        rename[temp] = name
        kept.append((name, body))
    out = [canonical(e.xreplace(inline).xreplace(rename)) for e in reduced]
    return kept, out


def _fresh_names(prefix: str, taken: set[str]) -> Iterator[str]:
    for i in itertools.count(1):
        name = f"{prefix}{i}"
        if name not in taken and name not in FUNCTION_NAMES:
            yield name


def branch_assignments(
    values: Mapping[sp.Symbol, sp.Expr], prefix: str = "k",
    min_size: int = MIN_INTERMEDIATE_NODES, simplify: bool = True,
) -> list[tuple[sp.Symbol, sp.Expr]]:
    """One branch as an ordered list of assignments: named intermediates and the unknowns
    (``values``, in their solving order, each using earlier unknowns), every intermediate
    placed just before the first assignment that uses it."""
    unknowns = list(values)
    exprs = [simplify_small(values[u]) if simplify else values[u] for u in unknowns]
    taken = {u.name for u in unknowns}
    pairs, reduced = intermediates(exprs, prefix=_free_prefix(prefix, taken), min_size=min_size)
    pending = dict(pairs)
    order = [name for name, _ in pairs]
    out: list[tuple[sp.Symbol, sp.Expr]] = []

    def emit(expr: sp.Expr) -> None:
        needed = _needed(expr, pending)
        for name in order:
            if name in needed:
                out.append((name, pending.pop(name)))

    for unknown, expr in zip(unknowns, reduced, strict=True):
        emit(expr)
        out.append((unknown, expr))
    return out


def _free_prefix(prefix: str, taken: set[str]) -> str:
    """``prefix`` unless an unknown is named like an intermediate (``k1``), then ``prefix_``."""
    while any(n.startswith(prefix) and n[len(prefix):].isdigit() for n in taken):
        prefix += "_"
    return prefix


def _needed(expr: sp.Expr, pending: Mapping[sp.Symbol, sp.Expr]) -> set[sp.Symbol]:
    """Pending intermediates ``expr`` uses, directly or through other pending ones."""
    needed: set[sp.Symbol] = set()
    stack = [s for s in expr.free_symbols if s in pending]
    while stack:
        name = stack.pop()
        if name in needed:
            continue
        needed.add(name)
        stack.extend(s for s in pending[name].free_symbols if s in pending)
    return needed


def listing(assignments: Sequence[tuple[sp.Symbol, sp.Expr]]) -> list[dict[str, str]]:
    """JSON rows ``{"name": ..., "expr": ...}`` (linkc syntax), in order."""
    return [{"name": name.name, "expr": to_text(expr)} for name, expr in assignments]


def readable(expr: sp.Expr) -> str:
    """``expr`` simplified (:func:`simplify_small`) in linkc syntax."""
    return to_text(simplify_small(expr))


def condition_text(kind: str, expr: sp.Expr) -> str:
    """``"expr >= 0"`` (``kind`` "real") or ``"expr != 0"`` (the sign of a product dropped:
    ``-l2 != 0`` is ``l2 != 0``)."""
    expr = simplify_small(expr)
    if kind == "real":
        return f"{to_text(expr)} >= 0"
    if isinstance(expr, sp.Mul) and expr.args[0].is_Number and expr.args[0] < 0:
        expr = -expr
    return f"{to_text(expr)} != 0"


def branch_text(values: Mapping[sp.Symbol, sp.Expr]) -> dict[str, str]:
    """``{unknown: text}`` of a branch, each value simplified and written in full (in terms
    of the earlier unknowns)."""
    return {u.name: readable(e) for u, e in values.items()}


def branch_listing(values: Mapping[sp.Symbol, sp.Expr]) -> list[dict[str, str]]:
    """The JSON listing of a branch: intermediates and unknowns in evaluation order."""
    return listing(branch_assignments(values))
