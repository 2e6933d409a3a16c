"""The linkage a command works on: loaded, renamed/placed, compiled, with ``--param``
overrides; and its closed form for ``--branch``."""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING

from linkc.cli.grammar import parse_assignments
from linkc.cli.run import warn

if TYPE_CHECKING:  # pragma: no cover - typing only
    from linkc.compiler.model import Linkage
    from linkc.symbolic.closed_form import ClosedFormLinkage


def compile_model(model: str, params: list[str] | None, *, name: str | None = None,
                  placement: str | None = None, relative: bool = False) -> Linkage:
    """Load ``model``, rename and place it, compile it (warnings to stderr) and apply the
    ``--param`` overrides."""
    from linkc.api import compile_linkage, load
    from linkc.numeric.reparam import with_parameters

    resolved = load(model)
    if name:
        from linkc.compiler.attach import rename_linkage

        resolved = rename_linkage(resolved, name)
    if placement is not None:
        from linkc.compiler.attach import place_linkage

        resolved = place_linkage(resolved, placement, absolute=not relative)
    linkage = compile_linkage(resolved)
    warn(linkage.warnings)
    overrides = parse_assignments(params, "--param", linkage.parameter_values())
    if overrides:
        linkage = with_parameters(linkage, overrides)
    return linkage


def closed_form(linkage: Linkage, branch: int | None) -> ClosedFormLinkage | None:
    """The linkage's closed form, or None with a note on stderr (numeric fallback);
    ``branch`` is range-checked."""
    from linkc.symbolic.closed_form import ClosedFormLinkage

    cf = ClosedFormLinkage(linkage)
    if not cf.available:
        print(f"note: {linkage.name} has no closed form ({cf.reason}); solving numerically",
              file=sys.stderr)
        return None
    if branch is not None:
        cf._branch(branch)  # range check: an ArgumentError naming `branch`
    return cf
