"""The linkage a command works on: loaded, renamed/placed, compiled, with ``--param``
overrides; and its closed form for ``--branch``."""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING

from linkc.cli.grammar import parse_assignments
from linkc.cli.lengths import PARAMETER, length_parameters
from linkc.cli.run import warn
from linkc.errors import LinkcError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from linkc.compiler.model import Linkage
    from linkc.symbolic.closed_form import ClosedFormLinkage


def compile_model(model: str, params: list[str] | None, *, name: str | None = None,
                  placement: str | None = None, relative: bool = False) -> Linkage:
    """Load ``model``, rename and place it, compile it (warnings to stderr) and apply the
    ``--param`` overrides; through the compile cache unless ``--no-cache`` or
    ``LINKC_NO_CACHE=1`` (:mod:`linkc.compiler.cache`)."""
    from linkc.cli.run import settings
    from linkc.compiler.cache import compile_cached

    options = _compile_options(params, name, placement, relative)
    linkage = compile_cached(model, options,
                             lambda: _compile(model, params, name, placement, relative),
                             enabled=not settings.get("no_cache", False))
    warn(linkage.warnings)
    return linkage


def _compile_options(params: list[str] | None, name: str | None, placement: str | None,
                     relative: bool) -> dict:
    """What the compile cache keys a command's linkage by, besides the model file."""
    from linkc.compiler.cache import command_options

    return command_options(params or (), name, placement, relative)


def derived(model: str, params: list[str] | None, what: tuple, build, *,
            name: str | None = None, placement: str | None = None,
            relative: bool = False):
    """``build()`` (which compiles by :func:`compile_model` with the same arguments)
    through the cache of derived values, keyed by the linkage and ``what``
    (:func:`linkc.compiler.cache.derived_cached`; off with ``--no-cache``)."""
    from linkc.cli.run import settings
    from linkc.compiler.cache import derived_cached

    return derived_cached(model, _compile_options(params, name, placement, relative), what,
                          build, enabled=not settings.get("no_cache", False))


def _compile(model: str, params: list[str] | None, name: str | None, placement: str | None,
             relative: bool) -> Linkage:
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
    try:
        overrides = parse_assignments(params, "--param", linkage.parameter_values(),
                                      length_parameters(linkage), PARAMETER)
        return with_parameters(linkage, overrides) if overrides else linkage
    except LinkcError:
        warn(linkage.warnings)  # the compile's warnings come before the error, as always
        raise


def closed_form(linkage: Linkage, branch: int | None,
                allow_numeric: bool = False) -> ClosedFormLinkage | None:
    """The linkage's closed form (``branch`` range-checked); without one an error naming the
    loops left numeric, or with ``allow_numeric`` None and a note on stderr (the caller
    then solves numerically)."""
    from linkc.errors import Location, SolveError
    from linkc.symbolic.closed_form import ClosedFormLinkage

    cf = ClosedFormLinkage(linkage)
    if not cf.available:
        numeric = cf.numeric_loops
        names = ", ".join(repr(lc.pair) for lc in numeric) or "none"
        if not allow_numeric:
            where = numeric[0].location if numeric else Location(linkage.path)
            raise SolveError(f"--branch {branch}: {linkage.name} has no closed form "
                             f"({cf.reason}); loops left numeric: {names} (add "
                             "--allow-numeric to solve numerically)", where)
        print(f"note: {linkage.name} has no closed form ({cf.reason}); loops left numeric: "
              f"{names}; solving numerically (--allow-numeric)", file=sys.stderr)
        return None
    if branch is not None:
        cf._branch(branch)  # range check: an ArgumentError naming `branch`
    return cf
