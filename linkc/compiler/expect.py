"""Evaluate a model's ``expect:`` assertions against its compiled linkage (``linkc check``)."""

from __future__ import annotations

from linkc.compiler.model import Linkage
from linkc.compiler.resolved import ResolvedModel
from linkc.errors import Diagnostic, LinkcError


def expect_problems(model: ResolvedModel) -> list[Diagnostic]:
    """Problems of the ``expect:`` block itself (unknown or repeated names), kept by a
    ``keep_expect_problems`` load."""
    return list(model.expect.problems) if model.expect is not None else []


def expectation_failures(linkage: Linkage) -> list[Diagnostic]:
    """The block's own problems, then one diagnostic per failed assertion (each located at
    its key in ``expect:``); an assertion with a problem is not compared, the others are."""
    exp = linkage.resolved.expect
    if exp is None:
        return []
    out: list[Diagnostic] = list(exp.problems)

    def where(key: str):
        return exp.locations.get(key, exp.location)

    if exp.mobility is not None and exp.mobility != linkage.mobility:
        out.append(Diagnostic(
            f"expected mobility {exp.mobility}, the compiled linkage has mobility "
            f"{linkage.mobility} (driving variables: "
            f"{', '.join(linkage.driving_variables) or 'none'})",
            where("mobility")))
    if exp.loops is not None and exp.loops != len(linkage.loops):
        out.append(Diagnostic(
            f"expected {exp.loops} loop(s), the compiled linkage has {len(linkage.loops)}",
            where("loops")))
    out += _driving_variables(linkage, where)
    out += _mode_and_values(linkage, where)
    return out


def _driving_variables(linkage: Linkage, where) -> list[Diagnostic]:
    """``expect: {driving_variables: [...]}``, compared as a set (the compiler orders the
    driving variables by pair definition; the assertion is about which ones drive); not
    compared when the list names an unknown or repeated variable (that is reported)."""
    exp = linkage.resolved.expect
    wanted = exp.driving_variables
    if wanted is None or len(set(wanted)) != len(wanted) or not set(wanted) <= set(
            v for pair in linkage.pairs for v in pair.variables):
        return []
    have = linkage.driving_variables
    missing = [v for v in wanted if v not in have]
    extra = [v for v in have if v not in wanted]
    if not missing and not extra:
        return []
    parts = ([f"not driving: {', '.join(missing)}"] if missing else []) + (
        [f"also driving: {', '.join(extra)}"] if extra else [])
    return [Diagnostic(
        f"expected driving variables [{', '.join(wanted)}], the compiled linkage has "
        f"[{', '.join(have)}] ({'; '.join(parts)})", where("driving_variables"))]


def _mode_and_values(linkage: Linkage, where) -> list[Diagnostic]:
    """``expect: {mode: K}`` and ``expect: {variables: {NAME: VALUE}}`` at the assembled
    ``drive:`` pose."""
    import math

    from linkc import joint_types
    from linkc.compiler.assembly import mode_index, reference_modes
    from linkc.expr import as_expr, symbol

    exp = linkage.resolved.expect
    out: list[Diagnostic] = []
    ref = linkage.reference
    angular = {v for pair in linkage.pairs
               for k, v in zip(joint_types.get(pair.type).freedoms, pair.variables, strict=True)
               if k == "R"}
    values = linkage.variable_values(ref)
    psub = {symbol(k): v for k, v in linkage.parameter_values(ref).items()}
    for name, expr in exp.variables.items():
        want = float(as_expr(expr).xreplace(psub))
        got = values[name]
        diff = math.remainder(got - want, 2 * math.pi) if name in angular else got - want
        if abs(diff) > exp.tolerance:
            out.append(Diagnostic(
                f"expected {name} = {want:.9g}, the assembled drive: pose has {got:.9g} "
                f"(tolerance {exp.tolerance:g}): {_mismatch_cause(linkage, name)}",
                exp.locations.get(f"variables.{name}", where("variables"))))
    if exp.mode is not None:
        search = reference_modes(linkage)
        k = mode_index(linkage, search, ref.x, ref.p)
        if k != exp.mode:
            now = f"mode {k}" if k is not None else "no isolated mode"
            out.append(Diagnostic(
                f"expected assembly mode {exp.mode}, the drive: pose is in {now} of the "
                f"{search.x.shape[0]} found at its driver values (linkc modes lists them)",
                where("mode")))
    return out


def _mismatch_cause(linkage: Linkage, name: str) -> str:
    """Why an expected joint value differs: a driver takes its ``drive:`` value, a loop
    variable depends on the assembly mode."""
    if name in linkage.frozen:
        return "it is frozen at its drive: value (change drive: or the expectation)"
    if name in linkage.driving_variables:
        return "it is a driving variable and takes its drive: value (change drive: or the " \
            "expectation)"
    return "the linkage assembled in another mode than intended (see linkc modes)"


def compile_and_check(model: ResolvedModel) -> list[Diagnostic]:
    """The compile step of ``linkc check``: compiler errors and failed expectations."""
    from linkc.compiler.compile import compile_linkage

    try:
        linkage = compile_linkage(model)
    except LinkcError as error:
        return list(error.diagnostics) + expect_problems(model)
    return list(linkage.warnings) + expectation_failures(linkage)
