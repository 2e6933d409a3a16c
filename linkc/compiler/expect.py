"""Evaluate a model's ``expect:`` assertions against its compiled linkage (``linkc check``)."""

from __future__ import annotations

from linkc.compiler.model import Linkage
from linkc.compiler.resolved import ResolvedModel
from linkc.errors import Diagnostic, LinkcError


def expectation_failures(linkage: Linkage) -> list[Diagnostic]:
    """One diagnostic per failed assertion, located at its key in ``expect:``."""
    exp = linkage.resolved.expect
    if exp is None:
        return []
    out: list[Diagnostic] = []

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
    if exp.driving_variables is not None and tuple(exp.driving_variables) != tuple(
        linkage.driving_variables
    ):
        out.append(Diagnostic(
            f"expected driving variables [{', '.join(exp.driving_variables)}], the compiled "
            f"linkage has [{', '.join(linkage.driving_variables)}]", where("driving_variables")))
    return out


def compile_and_check(model: ResolvedModel) -> list[Diagnostic]:
    """The compile step of ``linkc check``: compiler errors and failed expectations."""
    from linkc.compiler.compile import compile_linkage

    try:
        linkage = compile_linkage(model)
    except LinkcError as error:
        return list(error.diagnostics)
    return list(linkage.warnings) + expectation_failures(linkage)
