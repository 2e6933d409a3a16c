"""Composition (``attach:``, the manual's AttachLinkage): attached models inlined into one
:class:`ResolvedModel` before compilation.

Each attachment is another model file, resolved on its own (errors inside it point into
that file, its own ``attach:`` entries are inlined first), then copied into the host:

- every name of the instance (links, pairs, joint and implicit variables, simple and
  derived parameters) is qualified by the instance name: ``piston2.Crank``, ``piston2.p1``;
- ``common`` names are not qualified: a common simple parameter takes the host's value
  (the host must define it); a common joint variable is one coordinate shared by every
  pair that uses it (one crank angle drives all the pistons of the V-engine);
- the attachment's ground is replaced by ``base_link`` (default the host's workbench); its
  Ground -> Workbench placement becomes the fixed pair ``<as>.Base-0`` with the transform
  ``T_base_workbench = P_attach · P_own`` (the attach ``placement`` applied in the base
  link's frame on top of the attachment's own ``placement:``), or ``P_attach`` alone with
  ``absolute: true`` (PlaceLinkage with AbsolutePlacement);
- ``parameters`` overrides are expressions in the host's names: a constant keeps the
  parameter simple (with the new value), an expression of host parameters makes it a
  derived parameter of the host (the manual's ``phi -> phi1`` replacement).

The host's own pairs come first, then each instance's pairs in attach order. A model with
attachments lists its simple parameters sorted by their unqualified names, copies of one
name in instance order (the manual's Out[73]: ``d, l0, ..., p1, p1$1, ...``).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping
from dataclasses import replace
from pathlib import Path
from types import MappingProxyType
from typing import Any

import sympy

from linkc import budgets
from linkc import expr as lexpr
from linkc.compiler import transforms
from linkc.compiler.resolved import (
    DHParameters,
    GeometryItem,
    ImplicitBlock,
    Instance,
    ResolvedModel,
    ResolvedPair,
)
from linkc.errors import Diagnostic, Location, SemanticError
from linkc.expr import as_expr

#: nesting limit of attachments (a model attaching a model attaching ...)
MAX_DEPTH = 16
BASE_PAIR = "Base-0"


# ---------------------------------------------------------------------------- geometry
def attached_geometry(model: ResolvedModel) -> dict[str, tuple[GeometryItem, ...]]:
    """Geometry of every link of a composed model: the model's own ``geometry:`` first, then
    each attached instance's (nested ones included), its expressions renamed into the
    model's names; the model's own entry for a link replaces an instance's."""
    out: dict[str, tuple[GeometryItem, ...]] = dict(model.geometry)
    for inst in model.instances:
        sub = {lexpr.symbol(a): lexpr.symbol(b) for a, b in inst.names.items() if a != b}
        for link, items in inst.model.geometry.items():
            target = inst.names.get(link, link)
            if target not in out:
                out[target] = tuple(replace(item, data=_renamed(item.data, sub))
                                    for item in items)
    return out


def _renamed(value: Any, sub: Mapping[sympy.Symbol, sympy.Symbol]) -> Any:
    if isinstance(value, Mapping):
        return MappingProxyType({k: _renamed(v, sub) for k, v in value.items()})
    if isinstance(value, tuple):
        return tuple(_renamed(v, sub) for v in value)
    if isinstance(value, sympy.Basic):
        return value.xreplace(sub)
    return value


# ---------------------------------------------------------------------------- inlining
#: ``load(display_path, stack) -> ResolvedModel``: loads an attached file (its own
#: attachments inlined); ``stack`` holds the real paths of the files attaching it
Loader = Callable[[str, tuple[str, ...]], ResolvedModel]


def inline_attachments(
    host: ResolvedModel, document: Any, source: Any, base_dir: Path, stack: tuple[str, ...],
    load: Loader,
) -> ResolvedModel:
    """``host`` with every ``attach:`` entry of its ``document`` inlined (see module doc).

    ``source`` is the host's loaded file (for locations), ``base_dir`` the folder attached
    paths are relative to; ``stack`` holds the real paths of the models being attached
    around this one (cycle detection); ``load`` loads each attached file.
    Raises :class:`SemanticError` (located in the host), or the attached file's own errors.
    """
    if not document.attach:
        return host
    fresh = budgets.current_attach_session() is None
    with budgets.attach_session():  # the instance budget of the whole resolution
        if fresh:
            _check_instance_count(host, document, source, base_dir, stack)
        merger = _Merger(host, source, base_dir, (*stack, _real(host.path)), load)
        for i, attachment in enumerate(document.attach):
            merger.attach(i, attachment)
        return merger.result()


def _check_instance_count(host: ResolvedModel, document: Any, source: Any, base_dir: Path,
                          stack: tuple[str, ...]) -> None:
    """Count the instances the whole attach tree brings (reading each file once) before
    anything is merged: a fan-out of a few small files can ask for millions of them."""
    limit = budgets.ATTACH_INSTANCES.value
    memo: dict[str, int] = {}
    total = 0
    for i, att in enumerate(document.attach):
        total += 1 + _instances_of(att.model, base_dir, (*stack, _real(host.path)), memo, limit)
        if total > limit:
            raise SemanticError(budgets.ATTACH_INSTANCES.exceeded(
                None, f"too many attached model instances (attachment {att.as_!r} brings "
                "the total over the budget)"), source.locate(("attach", i, "model")))


def _instances_of(file: str, folder: Path, stack: tuple[str, ...], memo: dict[str, int],
                  limit: int) -> int:
    """Instances nested inside the attached ``file`` (capped at ``limit + 1``); files that
    cannot be attached count 0 (the merge reports them)."""
    from linkc.errors import LinkcError
    from linkc.schema import validate_document
    from linkc.source import load_source

    try:
        base = folder.resolve()
        target = (base / file).resolve()
        real = os.path.realpath(target)
        if os.path.isabs(file) or base not in target.parents or real in stack or \
                not target.is_file():
            return 0
    except (OSError, ValueError, RuntimeError):
        return 0
    if real not in memo:
        memo[real] = 0  # a cycle counts nothing (the merge reports it)
        try:
            doc = validate_document(load_source(target))
        except LinkcError:
            return 0
        count = 0
        for att in doc.attach:
            count += 1 + _instances_of(att.model, target.parent, (*stack, real), memo, limit)
            if count > limit:
                break
        memo[real] = min(count, limit + 1)
    return memo[real]


def _real(path: str) -> str:
    try:
        return os.path.realpath(path) if Path(path).is_file() else path
    except (OSError, ValueError):
        return path


class _Merger:
    def __init__(self, host: ResolvedModel, source: Any, base_dir: Path,
                 stack: tuple[str, ...], load: Loader) -> None:
        self.host = host
        self.base_dir = base_dir
        self.stack = stack
        self.source = source
        self._load = load
        self.parameters: dict[str, sympy.Expr] = dict(host.parameters)
        self.owner: dict[str, int] = {name: 0 for name in host.parameters}
        self.derived: dict[str, sympy.Expr] = dict(host.derived)
        self.implicit: list[ImplicitBlock] = list(host.implicit)
        self.pairs: list[ResolvedPair] = list(host.pairs)
        self.drive: dict[str, sympy.Expr] = {}
        self.freeze: list[str] = list(host.freeze)
        self.rates: dict[str, sympy.Expr] = {}
        self.time_drive: dict[str, sympy.Expr] = {}
        self.length_parameters: set[str] = set(getattr(host, "length_parameters", ()))
        self.locations: dict[str, Location] = {}
        self.instances: list[Instance] = []
        self.prefixes: dict[str, int] = {}
        self.links: list[str] = [host.ground, host.workbench]
        for pr in host.pairs:
            for link in (pr.lower, pr.upper):
                if link not in self.links:
                    self.links.append(link)
        self.link_set: set[str] = set(self.links)  # sets: linear in the instance count
        self.pair_links: set[str] = {n for pr in host.pairs for n in (pr.lower, pr.upper)}
        self.freeze_set: set[str] = set(self.freeze)
        self.variables: set[str] = {v for pr in host.pairs for v in pr.variables}
        self.implicit_vars: set[str] = {v for b in host.implicit for v in b.variables}
        self.pair_names: dict[str, Location] = {pr.name: pr.location for pr in host.pairs}

    # -- helpers ---------------------------------------------------------------------------
    def loc(self, path: tuple[str | int, ...], key: bool = False) -> Location:
        return self.source.locate_key(path) if key else self.source.locate(path)

    def fail(self, message: str, path: tuple[str | int, ...], key: bool = False) -> None:
        raise SemanticError(message, self.loc(path, key))

    def host_constants(self) -> set[str]:
        return set(self.host.parameters) | set(self.host.derived)

    def host_expression(self, value: Any, path: tuple[str | int, ...], what: str) -> sympy.Expr:
        where = self.loc(path)
        try:
            if isinstance(value, int | float) and not isinstance(value, bool) and value < 0:
                parsed = -lexpr.parse_expression(-value, where)
            else:
                parsed = lexpr.parse_expression(value, where)
        except (RecursionError, ValueError, ArithmeticError, TypeError) as error:
            raise SemanticError(f"cannot read expression: {error}", where) from None
        unknown = sorted(lexpr.free_names(parsed) - self.host_constants())
        if unknown:
            raise SemanticError(f"undefined name {unknown[0]!r} in {what} (only parameters "
                                "and derived names of this model)", where)
        return parsed

    # -- one attachment --------------------------------------------------------------------
    def attach(self, i: int, att: Any) -> None:
        base: tuple[str | int, ...] = ("attach", i)
        prefix = att.as_
        if prefix in self.prefixes:
            self.fail(f"instance name {prefix!r} is used twice (first by attachment "
                      f"{self.prefixes[prefix]})", (*base, "as"))
        self.prefixes[prefix] = i
        model = self.load(att.model, (*base, "model"))
        if model.length_unit != self.host.length_unit:
            self.fail(f"{att.model!r} measures lengths in {model.length_unit}, this model in "
                      f"{self.host.length_unit}: the units must agree", (*base, "model"))
        base_link = att.base_link or self.host.workbench
        if base_link not in self.link_set:
            self.fail(f"base link {base_link!r} is not a link of this model (nor of an earlier "
                      "attachment)", (*base, "base_link"))
        names = self.names_of(i, att, model, prefix, base_link)
        sub = {lexpr.symbol(a): lexpr.symbol(b) for a, b in names.items() if a != b}

        def ren(e: sympy.Expr) -> sympy.Expr:
            return as_expr(e).xreplace(sub)

        self.merge_parameters(att, model, names, ren, base)
        entry = self.loc(base)
        self.merge_pairs(att, model, names, sub, ren, prefix, base_link, entry, base)
        self.merge_drives(model, names, ren)
        self.instances.append(Instance(prefix, model, names, base_link, entry))
        for inner in model.instances:
            self.instances.append(Instance(
                f"{prefix}.{inner.prefix}", inner.model,
                {a: names.get(b, b) for a, b in inner.names.items()},
                names.get(inner.base_link, inner.base_link), inner.location))

    def merge_parameters(self, att: Any, model: ResolvedModel, names: dict[str, str],
                         ren: Callable[[sympy.Expr], sympy.Expr],
                         base: tuple[str | int, ...]) -> None:
        """The instance's simple, derived and implicit parameters, overrides applied: an
        override that is an expression of host names makes the parameter derived."""
        overrides: dict[str, sympy.Expr] = {}
        for name, value in att.parameters.items():
            path = (*base, "parameters", name)
            if name in att.common:
                self.fail(f"{name!r} is common: set its value in this model, not as an "
                          "override", path, key=True)
            if name not in model.parameters:
                kind = "a derived parameter" if name in model.derived else "not a parameter"
                self.fail(f"cannot override {name!r}: it is {kind} of {att.model!r} "
                          f"(its simple parameters: {', '.join(model.parameters) or 'none'})",
                          path, key=True)
            overrides[name] = self.host_expression(value, path, "parameter overrides")
        order = len(self.instances) + 1
        derived_first: dict[str, sympy.Expr] = {}
        for name, value in model.parameters.items():
            if name in att.common:
                continue
            target = names[name]
            value = overrides.get(name, ren(value))
            key = f"parameters.{name}"
            where = (self.loc((*base, "parameters", name), key=True) if name in overrides
                     else model.location_of(key))
            if lexpr.free_names(value):
                derived_first[target] = value
                self.locations[f"derived.{target}"] = where
            else:
                self.parameters[target] = value
                self.owner[target] = order
                self.locations[f"parameters.{target}"] = where
        self.derived.update(derived_first)
        for name, value in model.derived.items():
            self.derived[names[name]] = ren(value)
        for block in model.implicit:
            self.implicit.append(ImplicitBlock(tuple(names[v] for v in block.variables),
                                               tuple(ren(e) for e in block.equations),
                                               block.location))
        self.implicit_vars |= {names[v] for b in model.implicit for v in b.variables}

    def merge_pairs(self, att: Any, model: ResolvedModel, names: dict[str, str],
                    sub: dict[sympy.Symbol, sympy.Symbol],
                    ren: Callable[[sympy.Expr], sympy.Expr], prefix: str, base_link: str,
                    entry: Location, base: tuple[str | int, ...]) -> None:
        """The instance's Base pair (its placement, glued to the base link) and pairs."""
        own = sympy.Matrix(model.placement).xreplace(sub)
        if att.placement is not None:
            try:
                placed = transforms.transform_matrix(
                    att.placement,
                    lambda value, where: self.host_expression(value, where, "the placement"),
                    (*base, "placement"))
            except (ArithmeticError, ValueError, TypeError, RecursionError) as error:
                self.fail(f"cannot build the placement: {error}", (*base, "placement"))
            marker = sympy.Matrix(placed) if att.absolute else sympy.Matrix(placed) * own
        else:
            marker = sympy.eye(4) if att.absolute else own
        self.add_pair(ResolvedPair(
            name=f"{prefix}.{BASE_PAIR}", type="fixed", variables=(), lower=base_link,
            upper=names[model.workbench], lower_marker=sympy.ImmutableMatrix(marker),
            upper_marker=sympy.ImmutableMatrix(sympy.eye(4)), location=entry,
            instance=prefix), (*base, "as"))
        for pr in model.pairs:
            self.add_pair(self.rename_pair(pr, names, ren, prefix), (*base, "as"))
        for link in names.values():
            if link not in self.link_set and link in self.pair_links:
                self.links.append(link)
                self.link_set.add(link)

    def merge_drives(self, model: ResolvedModel, names: dict[str, str],
                     ren: Callable[[sympy.Expr], sympy.Expr]) -> None:
        """The instance's drive, freeze and rates, and the locations of its names."""
        for var, value in model.drive.items():
            self.drive.setdefault(names[var], ren(value))
        for var in model.freeze:
            if names[var] not in self.freeze_set:
                self.freeze.append(names[var])
                self.freeze_set.add(names[var])
        for var, value in getattr(model, "rates", {}).items():
            self.rates.setdefault(names[var], ren(value))
        for var, value in getattr(model, "time_drive", {}).items():
            self.time_drive.setdefault(names[var], ren(value))
        self.length_parameters.update(names[p] for p in getattr(model, "length_parameters", ())
                                      if p in names)
        for key, where in model.locations.items():
            section, _, rest = key.partition(".")
            if section in ("parameters", "derived", "variables", "drive", "rates") and \
                    rest in names:
                self.locations.setdefault(f"{section}.{names[rest]}", where)

    def load(self, file: str, path: tuple[str | int, ...]) -> ResolvedModel:
        if os.path.isabs(file) or file.startswith(("/", "\\")) or (
                len(file) > 1 and file[1] == ":"):
            self.fail("attached model paths must be relative to the model file", path)
        try:
            folder = self.base_dir.resolve()
            target = (folder / file).resolve()
            exists = target.is_file()
        except (OSError, ValueError, RuntimeError):
            self.fail(f"cannot read the attached model {file!r}", path)
        if target != folder and folder not in target.parents:
            self.fail(f"attached model {file!r} leaves the model's folder", path)
        if not exists:
            self.fail(f"attached model {file!r} does not exist (relative to {str(folder)!r})",
                      path)
        real = os.path.realpath(target)
        if real in self.stack:
            chain = [Path(p).name for p in self.stack[self.stack.index(real):]]
            self.fail(f"attaching {file!r} makes a cycle: {' -> '.join([*chain, target.name])}",
                      path)
        if len(self.stack) > MAX_DEPTH:
            self.fail(f"attachments nested more than {MAX_DEPTH} deep", path)
        display = os.path.relpath(target) if not os.path.isabs(str(self.host.path)) else \
            str(target)
        session = budgets.current_attach_session()
        key = (real, display, len(self.stack))
        cached = session.models.get(key) if session is not None else None
        if cached is not None:  # this file at this depth again: its instances count again
            budgets.count_attach_instances(1 + len(cached.instances), self.loc(path))
            return cached
        budgets.count_attach_instances(1, self.loc(path))  # its own ones count as it resolves
        model = self._load(display, self.stack)
        if session is not None:
            session.models[key] = model
        return model

    def names_of(self, i: int, att: Any, model: ResolvedModel, prefix: str,
                 base_link: str) -> dict[str, str]:
        """Local name -> host name for every name of the attached ``model``."""
        variables = {v for pr in model.pairs for v in pr.variables}
        implicit = {v for b in model.implicit for v in b.variables}
        names: dict[str, str] = {}
        for j, name in enumerate(att.common):
            path = ("attach", i, "common", j)
            if name in model.parameters:
                if name not in self.host_constants():
                    what = ("a joint variable" if name in self.variables else
                            "not a parameter")
                    self.fail(f"common parameter {name!r} of {att.model!r} is {what} of this "
                              "model: define it under parameters:", path)
            elif name in variables:
                if name in self.host_constants() or name in self.implicit_vars:
                    self.fail(f"common name {name!r} is a joint variable of {att.model!r} but "
                              "a parameter of this model", path)
            elif name in model.derived or name in implicit:
                self.fail(f"common name {name!r} is a derived parameter or implicit variable "
                          f"of {att.model!r}: only simple parameters and joint variables can "
                          "be common", path)
            else:
                self.fail(f"common name {name!r} is not a parameter or joint variable of "
                          f"{att.model!r}", path)
            names[name] = name
        locals_ = [*model.parameters, *model.derived, *implicit, *variables]
        for name in locals_:
            names.setdefault(name, f"{prefix}.{name}")
        for pr in model.pairs:
            for link in (pr.lower, pr.upper):
                names.setdefault(link, base_link if link == model.ground else f"{prefix}.{link}")
        names[model.ground] = base_link
        names.setdefault(model.workbench, f"{prefix}.{model.workbench}")
        self.variables |= {names[v] for v in variables}
        return names

    @staticmethod
    def rename_pair(pr: ResolvedPair, names: dict[str, str], ren: Any,
                    prefix: str) -> ResolvedPair:
        def mat(m: Any) -> sympy.ImmutableMatrix:
            return sympy.ImmutableMatrix(sympy.Matrix(m).applyfunc(ren))

        dh = None
        if pr.dh is not None:
            dh = DHParameters(ren(pr.dh.a), ren(pr.dh.d), ren(pr.dh.alpha), ren(pr.dh.theta))
        return replace(
            pr,
            name=f"{prefix}.{pr.name}",
            variables=tuple(names[v] for v in pr.variables),
            lower=names[pr.lower], upper=names[pr.upper],
            lower_marker=mat(pr.lower_marker), upper_marker=mat(pr.upper_marker), dh=dh,
            limits={names[v]: (ren(a), ren(b)) for v, (a, b) in pr.limits.items()},
            pose={names[v]: ren(e) for v, e in pr.pose.items()},
            loop_variables=(tuple(names[v] for v in pr.loop_variables)
                            if pr.loop_variables is not None else None),
            instance=f"{prefix}.{pr.instance}" if pr.instance else prefix,
        )

    def add_pair(self, pr: ResolvedPair, path: tuple[str | int, ...]) -> None:
        if pr.name in self.pair_names:
            self.fail(f"name clash: the attached pair {pr.name!r} has the name of pair "
                      f"{pr.name!r} of this model ({self.pair_names[pr.name]})", path)
        self.pair_names[pr.name] = pr.location
        self.pairs.append(pr)
        self.pair_links.update((pr.lower, pr.upper))

    # -- the merged model ------------------------------------------------------------------
    def result(self) -> ResolvedModel:
        def key(name: str) -> tuple[str, str, int]:
            local = name.rsplit(".", 1)[-1]
            return (local.casefold(), local, self.owner.get(name, 0))

        params = {n: self.parameters[n] for n in sorted(self.parameters, key=key)}
        self._check_sizes()
        full: dict[sympy.Symbol, sympy.Expr] = {}
        for name, expr in self.derived.items():
            full[lexpr.symbol(name)] = as_expr(expr).xreplace(full)

        def simple(e: sympy.Expr) -> sympy.Expr:
            return as_expr(e).xreplace(full)

        drive = {k: simple(v) for k, v in self.drive.items()}
        drive.update(self.host.drive)
        rates = {k: v for k, v in self.rates.items()}
        rates.update(getattr(self.host, "rates", {}))
        time_drive = {k: simple(v) for k, v in self.time_drive.items()}
        time_drive.update(getattr(self.host, "time_drive", {}))
        locations = {**self.locations, **self.host.locations}
        self._check_names()
        extra: dict[str, Any] = {}
        if hasattr(self.host, "rates"):
            extra["rates"] = rates
        if hasattr(self.host, "time_drive"):
            extra["time_drive"] = time_drive
        if hasattr(self.host, "length_parameters"):
            extra["length_parameters"] = frozenset(self.length_parameters & set(params))
        return replace(
            self.host, parameters=params, derived=dict(self.derived),
            implicit=tuple(self.implicit), pairs=tuple(self.pairs), drive=drive,
            freeze=tuple(self.freeze), locations=locations,
            instances=(*self.host.instances, *self.instances), **extra,
        )

    def _check_sizes(self) -> None:
        """Overrides can make an instance's derived parameters (and so its markers) grow:
        check the merged model against the expression budget."""
        sizes: dict[sympy.Symbol, int] = {}
        for name, expr in self.derived.items():
            where = self.locations.get(f"derived.{name}", self.loc(()))
            budgets.check_expression(as_expr(expr), sizes, where,
                                     f"derived parameter {name!r}")
            sizes[lexpr.symbol(name)] = budgets.tree_size(as_expr(expr), sizes)
        for pr in self.pairs:
            for marker in (pr.lower_marker, pr.upper_marker):
                for entry in marker.flat():
                    budgets.check_expression(entry, sizes, pr.location,
                                             f"a joint marker of pair {pr.name!r}")

    def _check_names(self) -> None:
        """A common variable introduced by an attachment that the host also uses as a
        parameter name is caught in names_of; here: host expect/drive names all exist."""
        known = {v for pr in self.pairs for v in pr.variables}
        problems = []
        for var in self.host.drive:
            if var not in known:
                problems.append(Diagnostic(f"drive: {var!r} is not a joint variable of this "
                                           "model or of an attachment",
                                           self.host.location_of(f"drive.{var}")))
        if problems:
            raise SemanticError(diagnostics=problems)



# ------------------------------------------------------------- RenameLinkage, PlaceLinkage
def rename_linkage(model: ResolvedModel, name: str) -> ResolvedModel:
    """RenameLinkage: ``model`` under the linkage name ``name`` (a link-name-like string)."""
    from linkc.errors import ArgumentError
    from linkc.schema.types import LINK_NAME_RE

    if not LINK_NAME_RE.fullmatch(name):
        raise ArgumentError(f"`name`: {name!r} is not a valid linkage name (letters, digits, "
                            "_ . and -, starting with a letter or _)")
    return replace(model, name=name)


def place_linkage(model: ResolvedModel, text: str, *, absolute: bool = True) -> ResolvedModel:
    """PlaceLinkage: ``model`` with its Ground -> Workbench transform set to the transform
    written in ``text`` (YAML/JSON flow syntax of format v1, e.g. ``{rotate: {axis: z,
    angle: 30deg}, translate: [0, 0, 10]}``; entries may use the model's parameters).
    ``absolute=False`` applies it on top of the current placement (``T · P_model``)."""
    from linkc.errors import LinkcError, UsageError

    try:  # a malformed option value is a usage error, exit 2
        return _place_linkage(model, text, absolute)
    except UsageError:
        raise
    except LinkcError as error:
        raise UsageError(diagnostics=error.diagnostics) from None


def _place_linkage(model: ResolvedModel, text: str, absolute: bool) -> ResolvedModel:
    from pydantic import TypeAdapter, ValidationError

    from linkc.schema.models import Transform
    from linkc.schema.validate import diagnostics_from
    from linkc.source import load_text

    source = load_text(text, "<--placement>", fragment="a transform such as "
                                                        "'{translate: [0, 0, 10]}'")
    try:
        spec = TypeAdapter(Transform).validate_python(source.data)
    except ValidationError as error:
        first = diagnostics_from(error, source)[0]
        raise SemanticError(f"--placement is not a transform: {first.message} (write e.g. "
                            "'{translate: [0, 0, 10]}')", first.location) from None
    allowed = set(model.parameters) | set(model.derived)

    def parse(value: Any, path: tuple[str | int, ...]) -> sympy.Expr:
        where = source.locate(path)
        parsed = lexpr.parse_expression(value, where)
        unknown = sorted(lexpr.free_names(parsed) - allowed)
        if unknown:
            raise SemanticError(f"undefined name {unknown[0]!r} in --placement (only "
                                "parameters and derived names)", where)
        return parsed

    try:
        matrix = sympy.Matrix(transforms.transform_matrix(spec, parse, ()))
    except (ArithmeticError, ValueError, TypeError, RecursionError) as error:
        raise SemanticError(f"cannot build the --placement transform: {error}",
                            source.locate(())) from None
    _check_rigid_placement(model, matrix, source.locate(()))
    if not absolute:
        matrix = matrix * sympy.Matrix(model.placement)
    return replace(model, placement=sympy.ImmutableMatrix(matrix))


def _check_rigid_placement(model: ResolvedModel, matrix: sympy.Matrix, where: Location) -> None:
    """A ``--placement`` whose value at the model's parameters is not a rigid transform is
    this option's error, not the model file's."""
    import numpy as np

    values = {lexpr.symbol(k): v for k, v in model.parameters.items()}
    for name, expr in model.derived.items():
        values[lexpr.symbol(name)] = as_expr(expr).xreplace(values)
    try:
        a = np.array(matrix.xreplace(values).evalf(), dtype=float)
    except (TypeError, ValueError):  # not numeric here: the compiler checks it
        return
    r = a[:3, :3]
    if not (np.allclose(r.T @ r, np.eye(3), atol=1e-9) and np.allclose(a[3], [0, 0, 0, 1])
            and np.linalg.det(r) > 0):
        raise SemanticError("--placement is not a rigid transform (its rotation part must be "
                            "orthonormal with determinant +1)", where)
