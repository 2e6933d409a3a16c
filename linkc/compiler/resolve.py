"""The resolver (pipeline stage 3): a validated document becomes a :class:`ResolvedModel`.

Every expression is parsed with :mod:`linkc.expr`, joint markers become 4x4 sympy matrices
(in each link's LLRF; in-place and DH pairs are converted), and the semantic checks run over
the whole document. All problems are reported together in one :class:`SemanticError`
(expression syntax errors included), each located at the offending node.

Keys of ``ResolvedModel.locations`` are dotted document paths with 0-based list indices
(``"pairs.3"`` is the fourth pair, ``"pairs.3.loop_variables"``, ``"parameters.l1"``,
``"drive.theta1"``, ``"expect.mobility"``), plus ``"variables.<name>"`` for the place where
each joint variable is declared.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable
from dataclasses import replace
from pathlib import Path
from typing import Any

import sympy

from linkc import budgets, joint_types
from linkc import expr as lexpr
from linkc.colors import color_rgb
from linkc.compiler import transforms
from linkc.compiler.resolved import (
    DHParameters,
    DriveBy,
    Expectations,
    GeometryItem,
    ImplicitBlock,
    ResolvedModel,
    ResolvedMotion,
    ResolvedPair,
    TracePoint,
    frozen,
)
from linkc.errors import Diagnostic, LinkcError, Location, SemanticError, did_you_mean, quote
from linkc.schema.models import Document, LinkMarker, TransformStep

DocPath = tuple[str | int, ...]
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def lexpr_name(text: str) -> bool:
    """True when ``text`` is a bare name (no operators, numbers or units)."""
    return bool(_NAME.fullmatch(text)) and "__" not in text

#: name of the Ground -> Workbench pair that the compiler adds
PLACEMENT_PAIR = "Base-0"
#: the time symbol of time-driven drive: values (ReplaceDrivingVariables)
TIME = "t"


def _reserved_names() -> frozenset[str]:
    """Function and constant names of the expression language (not usable as names)."""
    return frozenset(lexpr.RESERVED_NAMES)


def _dotted(path: DocPath) -> str:
    return ".".join(str(p) for p in path)


def _pair_default_name(kind: str, index: int) -> str:
    """``RotationalJoint-4`` for the fourth pair (1-based, as in the manual)."""
    return f"{kind.capitalize()}Joint-{index + 1}"


class _Resolver:
    """Collects diagnostics while building the resolved model."""

    def __init__(self, doc: Document, source: Any, base_dir: Path) -> None:
        self.doc = doc
        self.source = source
        self.base_dir = base_dir
        self.diagnostics: list[Diagnostic] = []
        self.locations: dict[str, Location] = {}
        self.reserved = _reserved_names()
        self.parameters: list[str] = list(doc.parameters)
        self.derived: list[str] = list(doc.derived)
        self.implicit_vars: list[str] = []
        self.joint_vars: dict[str, int] = {}  # variable -> pair index
        self.links: list[str] = [doc.ground, doc.workbench]
        self.time_drive: dict[str, sympy.Expr] = {}
        #: derived symbol -> nodes of its expression with earlier derived ones substituted
        self.derived_sizes: dict[sympy.Symbol, int] = {}
        self.pair_vars: list[tuple[str, ...]] = []
        #: parameters and derived names whose values are angles by their writing (30deg)
        self.angle_names: set[str] = set()
        self._angles_reported: set[str] = set()
        #: parameters and derived names written in length slots (see check_length)
        self.length_names: set[str] = set()

    # -- locating and reporting --------------------------------------------------------------
    def loc(self, path: DocPath) -> Location:
        return self.source.locate(path)

    def key_loc(self, path: DocPath) -> Location:
        return self.source.locate_key(path)

    def error(self, message: str, path: DocPath, *, key: bool = False) -> None:
        where = self.key_loc(path) if key else self.loc(path)
        self.diagnostics.append(Diagnostic(message, where))

    def remember(self, path: DocPath, *, key: bool = False) -> Location:
        where = self.key_loc(path) if key else self.loc(path)
        self.locations[_dotted(path)] = where
        return where

    def _name_location(self, value: Any, path: DocPath, name: str) -> Location:
        """The position of ``name`` inside the expression text at ``path`` (best effort)."""
        where = self.loc(path)
        if isinstance(value, str) and "\n" not in value:
            found = re.search(rf"(?<![A-Za-z0-9_]){re.escape(name)}(?![A-Za-z0-9_])", value)
            if found:
                return where.shifted(found.start())
        return where

    # -- expressions -------------------------------------------------------------------------
    def expression(
        self,
        value: Any,
        path: DocPath,
        allowed: Iterable[str],
        what: str,
        *,
        equation: bool = False,
        label: str = "the expression",
    ) -> sympy.Expr:
        """Parse ``value`` at ``path``; report names outside ``allowed`` (``what`` says where)
        and expressions too large with their derived parameters substituted (``label``)."""
        where = self.loc(path)
        try:
            if equation:
                parsed = lexpr.parse_equation(value, where)
            elif isinstance(value, int | float) and not isinstance(value, bool) and value < 0:
                parsed = -lexpr.parse_expression(-value, where)
            else:
                parsed = lexpr.parse_expression(value, where)
        except LinkcError as error:
            self.diagnostics.extend(error.diagnostics)
            return sympy.S.Zero
        except (RecursionError, ValueError, ArithmeticError, TypeError) as error:
            self.diagnostics.append(Diagnostic(f"cannot read expression: {error}", where))
            return sympy.S.Zero
        try:
            budgets.check_expression(parsed, self.derived_sizes, where, label)
        except SemanticError as error:
            self.diagnostics.extend(error.diagnostics)
            return sympy.S.Zero
        allowed_set = set(allowed)
        for name in sorted(lexpr.free_names(parsed) - allowed_set):
            self.diagnostics.append(
                Diagnostic(self._unknown_name(name, allowed_set, what),
                           self._name_location(value, path, name))
            )
        return parsed

    def _unknown_name(self, name: str, allowed: set[str], what: str) -> str:
        if name in self.joint_vars:
            return f"joint variable {name!r} cannot be used in {what}"
        if name in self.implicit_vars:
            return f"implicit variable {name!r} cannot be used in {what}"
        if name in self.derived and name not in allowed:
            if what == "derived parameters":
                return f"{name!r} is defined later in derived: (use only earlier derived names)"
            return f"derived parameter {name!r} cannot be used in {what}"
        if name in self.parameters and name not in allowed:
            return f"parameter {name!r} cannot be used in {what}"
        return f"undefined name {name!r} in {what}" + did_you_mean(name, allowed)

    def check_length(self, value: Any, path: DocPath, what: str) -> None:
        """A located error when ``value``, written in a length slot (``what``), is an angle
        by its writing (``2deg``, an angle parameter; :mod:`linkc.compiler.units`); an
        angle parameter is reported once, at its definition."""
        from linkc.compiler.units import angle_at

        if not isinstance(value, str):
            return
        self._note_lengths(value)
        index = angle_at(value, self.angle_names)
        if index is None:
            return
        word = re.match(r"[A-Za-z_][A-Za-z0-9_]*", value[index:])
        if word and word.group() in self.angle_names:
            name = word.group()
            if name in self._angles_reported:
                return
            self._angles_reported.add(name)
            section = "parameters" if name in self.doc.parameters else "derived"
            use = self.loc(path)
            self.error(f"{name!r} is an angle ({getattr(self.doc, section)[name]}) but is used "
                       f"as a length ({what}, line {use.line}): lengths are plain numbers in "
                       "the model's length unit, without deg or rad", (section, name))
            return
        self.diagnostics.append(Diagnostic(
            f"{what} is a length, but {value.strip()!r} is an angle: lengths are plain numbers "
            "in the model's length unit, without deg or rad", self.loc(path).shifted(index)))

    def _note_lengths(self, value: str) -> None:
        """Record the parameters and derived names that ``value`` (a length slot) uses as
        lengths: an angle in their place would make it an angle."""
        from linkc.compiler.units import angle_at

        names = set(re.findall(r"[A-Za-z_][A-Za-z0-9_]*", value))
        for name in sorted((names & self.constants()) - self.length_names):
            if angle_at(value, {name}) is not None:
                self.length_names.add(name)

    def length_parameters(self) -> frozenset[str]:
        """The simple parameters used as lengths, directly or through derived ones."""
        for name in reversed(list(self.doc.derived)):  # later ones use earlier ones
            if name in self.length_names:
                self._note_lengths(str(self.doc.derived[name]))
        return frozenset(self.length_names & set(self.parameters))

    def constants(self) -> set[str]:
        """Names usable in markers, limits, poses, geometry: parameters and derived."""
        return set(self.parameters) | set(self.derived)

    def transform(self, spec: Any, path: DocPath, allowed: set[str], what: str) -> Any:
        """The 4x4 matrix of ``spec`` (identity when None); entries may use ``allowed``."""

        def parse(value: Any, where: DocPath) -> sympy.Expr:
            if len(where) >= 2 and where[-2] in ("translate", "origin"):
                self.check_length(value, where, f"a {where[-2]} coordinate")
            return self.expression(value, where, allowed, what)

        if spec is None:
            return transforms.identity()
        steps = spec if isinstance(spec, list) else [spec]
        for i, step in enumerate(steps):
            self._check_step(step, (*path, i) if isinstance(spec, list) else path)
        try:
            matrix = transforms.transform_matrix(spec, parse, path)
        except (ArithmeticError, ValueError, TypeError, RecursionError) as error:
            self.error(f"cannot build the transform: {error}", path)
            return transforms.identity()
        return self.sized_matrix(matrix, path, "the transform")

    def sized_matrix(self, matrix: Any, path: DocPath, label: str) -> Any:
        """``matrix``, or the identity with a located error when an entry is too large with
        the derived parameters substituted (:data:`linkc.budgets.EXPRESSION_NODES`)."""
        try:
            for entry in matrix:
                budgets.check_expression(entry, self.derived_sizes, self.loc(path), label)
        except SemanticError as error:
            self.diagnostics.extend(error.diagnostics)
            return transforms.identity()
        return matrix

    def _check_step(self, step: TransformStep, path: DocPath) -> None:
        def zero(vector: list[Any] | None) -> bool:
            return vector is not None and all(
                isinstance(v, int | float) and not isinstance(v, bool) and v == 0 for v in vector
            )

        if step.z is not None and zero(step.z):
            self.error("the z direction must not be the zero vector", (*path, "z"))
        if step.rotate is not None and not isinstance(step.rotate.axis, str):
            if zero(step.rotate.axis):
                self.error("the rotation axis must not be the zero vector",
                           (*path, "rotate", "axis"))
        if step.matrix is not None:
            last = step.matrix[3]
            if any(isinstance(v, int | float) and v != want
                   for v, want in zip(last, (0, 0, 0, 1), strict=True)):
                self.error("the last row of a homogeneous matrix must be [0, 0, 0, 1]",
                           (*path, "matrix", 3))

    # -- names -------------------------------------------------------------------------------
    def check_name(self, name: str, path: DocPath, kind: str) -> bool:
        if name in self.reserved:
            self.error(f"{name!r} is a reserved name (a function or constant); rename the {kind}",
                       path)
            return False
        return True

    def declare_names(self) -> None:
        doc = self.doc
        for name in doc.parameters:
            self.check_name(name, ("parameters", name), "parameter")
            self.remember(("parameters", name), key=True)
        for name in doc.derived:
            self.remember(("derived", name), key=True)
            if name in doc.parameters:
                self.error(f"derived parameter {name!r} is already a simple parameter",
                           ("derived", name), key=True)
            else:
                self.check_name(name, ("derived", name), "derived parameter")
        for b, block in enumerate(doc.implicit):
            self.remember(("implicit", b))
            for v, name in enumerate(block.variables):
                path: DocPath = ("implicit", b, "variables", v)
                if name in doc.parameters or name in doc.derived:
                    self.error(f"implicit variable {name!r} is already a parameter", path)
                elif name in self.implicit_vars:
                    self.error(f"implicit variable {name!r} is defined twice", path)
                elif self.check_name(name, path, "variable"):
                    self.implicit_vars.append(name)
        self.pair_vars = [self._declared_variables(pair) for pair in doc.pairs]
        for p, pair in enumerate(doc.pairs):
            for v, name in enumerate(self.pair_vars[p]):
                path = ("pairs", p, "variables", v) if pair.variables else (
                    "pairs", p, "dh", self._dh_moving(pair) or "theta")
                if name in self.joint_vars:
                    first = self.joint_vars[name]
                    self.error(f"joint variable {name!r} is defined twice (first in pair {first})",
                               path)
                elif name in doc.parameters or name in doc.derived:
                    self.error(f"joint variable {name!r} clashes with a parameter of that name",
                               path)
                elif name in self.implicit_vars:
                    self.error(f"joint variable {name!r} clashes with an implicit variable", path)
                elif self.check_name(name, path, "variable"):
                    self.joint_vars[name] = p
                    self.locations[f"variables.{name}"] = self.loc(path)
            for side in ("lower", "upper"):
                end = getattr(pair, side)
                link = end.link if isinstance(end, LinkMarker) else end
                if link not in self.links:
                    self.links.append(link)

    @staticmethod
    def _dh_moving(pair: Any) -> str | None:
        """``"theta"`` / ``"d"``: the DH parameter of ``pair``'s joint variable, if any."""
        try:
            return joint_types.get(pair.type).dh_parameter
        except LinkcError:
            return None

    def _declared_variables(self, pair: Any) -> tuple[str, ...]:
        """The pair's ``variables``; for a ``dh:`` pair without them, the bare new name its
        ``theta`` (rotational) or ``d`` (translational) is written as."""
        if pair.variables or pair.dh is None:
            return tuple(pair.variables)
        moving = self._dh_moving(pair)
        value = getattr(pair.dh, moving) if moving else None
        if not isinstance(value, str) or not lexpr_name(value.strip()):
            return ()
        name = value.strip()
        taken = (set(self.parameters) | set(self.derived) | set(self.implicit_vars)
                 | set(self.joint_vars) | self.reserved)
        return () if name in taken else (name,)

    # -- sections ----------------------------------------------------------------------------
    def resolve_parameters(self) -> tuple[dict[str, sympy.Expr], dict[str, sympy.Expr]]:
        params: dict[str, sympy.Expr] = {}
        for name, value in self.doc.parameters.items():
            params[name] = self.expression(
                value, ("parameters", name), set(), "simple parameters (constants only; "
                "use derived: for expressions of parameters)"
            )
            self._note_angle(name, value)
        derived: dict[str, sympy.Expr] = {}
        earlier = set(self.parameters)
        for name, value in self.doc.derived.items():
            derived[name] = self.expression(value, ("derived", name), earlier,
                                            "derived parameters",
                                            label=f"derived parameter {name!r}")
            self.derived_sizes[lexpr.symbol(name)] = budgets.tree_size(derived[name],
                                                                       self.derived_sizes)
            earlier.add(name)
            self._note_angle(name, value)
        return params, derived

    def is_length_variable(self, var: str) -> bool:
        """True when ``var`` is a translational freedom of its pair (a length)."""
        p = self.joint_vars.get(var, -1)
        if p < 0 or var not in self.pair_vars[p]:
            return False
        try:
            kinds = joint_types.get(self.doc.pairs[p].type).freedoms
        except LinkcError:
            return False
        k = self.pair_vars[p].index(var)
        return k < len(kinds) and kinds[k] == "T"

    def _note_angle(self, name: str, value: Any) -> None:
        from linkc.compiler.units import angle_at

        if angle_at(value, self.angle_names) is not None:
            self.angle_names.add(name)

    def resolve_implicit(self) -> tuple[ImplicitBlock, ...]:
        allowed = self.constants() | set(self.implicit_vars) | set(self.joint_vars)
        blocks = []
        for b, block in enumerate(self.doc.implicit):
            equations = tuple(
                self.expression(eq, ("implicit", b, "equations", e), allowed,
                                "implicit equations", equation=True)
                for e, eq in enumerate(block.equations)
            )
            blocks.append(ImplicitBlock(tuple(block.variables), equations,
                                        self.loc(("implicit", b))))
        return tuple(blocks)

    def resolve_pairs(self) -> tuple[ResolvedPair, ...]:
        out: list[ResolvedPair] = []
        names: dict[str, int] = {}
        for p, pair in enumerate(self.doc.pairs):
            resolved = self.resolve_pair(p, pair)
            if resolved.name == PLACEMENT_PAIR:
                self.error(f"the pair name {PLACEMENT_PAIR!r} is reserved for the placement",
                           ("pairs", p, "name"))
            elif resolved.name in names:
                self.error(f"pair name {resolved.name!r} is used twice (first by pair "
                           f"{names[resolved.name]})", ("pairs", p, "name"))
            else:
                names[resolved.name] = p
            out.append(resolved)
        return tuple(out)

    def resolve_pair(self, p: int, pair: Any) -> ResolvedPair:
        base: DocPath = ("pairs", p)
        joint = joint_types.get(pair.type, self.loc((*base, "type")))
        kind = joint.name
        name = pair.name or _pair_default_name(kind, p)
        pair_loc = self.remember(base)
        keys = ("type", "name", "variables", "lower", "upper", "in_place", "dh", "limits",
                "pose", "loop_variables", "locking", "enforce_dof")
        locations = {}
        data = self.source.data["pairs"][p]
        for key in keys:
            if key in data:
                locations[key] = self.remember((*base, key))
        variables = self.pair_vars[p]
        freedoms = len(joint.freedoms)
        if len(variables) != freedoms:
            where: DocPath = (*base, "variables") if "variables" in data else (*base, "type")
            self.error(f"a {kind} pair takes {freedoms} joint variable"
                       f"{'' if freedoms == 1 else 's'}, got {len(variables)}", where)
        lower, upper = (self._link_of(pair.lower), self._link_of(pair.upper))
        if lower == upper:
            self.error(f"the two links of a pair must differ (both are {lower!r})",
                       (*base, "upper"))
        constants = self.constants()
        what = "joint markers (only parameters and derived names)"
        lower_marker = upper_marker = transforms.identity()
        dh = None
        if pair.dh is not None and pair.in_place is not None:
            self.error("a pair takes either dh or in_place, not both", (*base, "dh"), key=True)
        if pair.in_place is not None or pair.dh is not None:
            form = "in_place" if pair.in_place is not None else "dh"
            for side in ("lower", "upper"):
                if isinstance(getattr(pair, side), LinkMarker):
                    self.error(f"with {form}, {side!r} must be a plain link name (no marker)",
                               (*base, side))
        if pair.dh is not None:
            dh = self._resolve_dh(base, joint, pair, variables, constants)
        elif pair.in_place is not None:
            path = (*base, "in_place")
            frame_l = self.transform(pair.in_place.lower_frame, (*path, "lower_frame"),
                                     constants, what)
            frame_u = self.transform(pair.in_place.upper_frame, (*path, "upper_frame"),
                                     constants, what)
            joint = self.transform(pair.in_place.joint, (*path, "joint"), constants, what)
            lower_marker = self.sized_matrix(sympy.ImmutableMatrix(
                transforms.rigid_inverse(frame_l) * joint), path, "the in_place marker")
            upper_marker = self.sized_matrix(sympy.ImmutableMatrix(
                transforms.rigid_inverse(frame_u) * joint), path, "the in_place marker")
        else:
            lower_marker = self._marker(pair.lower, (*base, "lower"), constants, what)
            upper_marker = self._marker(pair.upper, (*base, "upper"), constants, what)
        limits = self._resolve_limits(base, pair, variables, constants)
        pose = {}
        for var, value in pair.pose.items():
            if self._own_variable(var, variables, (*base, "pose", var)):
                if self.is_length_variable(var):
                    self.check_length(value, (*base, "pose", var),
                                      f"pose: {var!r} (a translation offset)")
                pose[var] = self.expression(value, (*base, "pose", var), constants, "joint poses")
        loop_variables = None
        if pair.loop_variables is not None:
            seen: set[str] = set()
            for i, var in enumerate(pair.loop_variables):
                path = (*base, "loop_variables", i)
                if var in seen:
                    self.error(f"loop variable {var!r} is listed twice", path)
                elif var not in self.joint_vars:
                    self.error(self._not_a_variable(var, "loop variable"), path)
                seen.add(var)
            loop_variables = tuple(pair.loop_variables)
        enforce = None
        if pair.enforce_dof is not None:
            enforce = (pair.enforce_dof.rotation, pair.enforce_dof.translation)
        return ResolvedPair(
            name=name, type=kind, variables=variables, lower=lower, upper=upper,
            lower_marker=lower_marker, upper_marker=upper_marker, dh=dh, limits=limits,
            pose=pose, loop_variables=loop_variables, locking=pair.locking,
            enforce_dof=enforce, location=pair_loc, locations=locations,
        )

    @staticmethod
    def _link_of(end: Any) -> str:
        return end.link if isinstance(end, LinkMarker) else end

    def _marker(self, end: Any, path: DocPath, constants: set[str], what: str) -> Any:
        if isinstance(end, LinkMarker):
            return self.transform(end.marker, (*path, "marker"), constants, what)
        return transforms.identity()

    def _resolve_dh(
        self, base: DocPath, joint: joint_types.JointType, pair: Any,
        variables: tuple[str, ...], constants: set[str],
    ) -> DHParameters | None:
        path = (*base, "dh")
        kind = joint.name
        moving = joint.dh_parameter
        if moving is None:
            self.error(f"dh takes a {' or '.join(joint_types.dh_types())} pair, not {kind}",
                       path, key=True)
            return None
        var = variables[0] if len(variables) == 1 else None
        values: dict[str, sympy.Expr] = {}
        for key in ("a", "d", "alpha", "theta"):
            given = getattr(pair.dh, key)
            if given is None:
                if key == moving and var is not None:
                    values[key] = lexpr.symbol(var)
                else:
                    values[key] = sympy.S.Zero
                continue
            allowed = constants | ({var} if key == moving and var else set())
            what = f"dh {key}" + (" (parameters, derived names and the joint variable)"
                                  if key == moving else " (parameters and derived names)")
            if key in ("a", "d"):
                self.check_length(given, (*path, key), f"dh {key}")
            values[key] = self.expression(given, (*path, key), allowed, what)
            if key == moving and var is not None and var not in lexpr.free_names(values[key]):
                self.error(f"dh {key} of a {kind} pair must contain its joint variable {var!r}",
                           (*path, key))
            elif key == moving and var is not None and lexpr.symbol(var) in sympy.expand(
                    values[key] - lexpr.symbol(var)).free_symbols:
                self.error(f"dh {key} of a {kind} pair must be its joint variable plus a "
                           f"constant offset ({var} + offset), not {given}", (*path, key))
        return DHParameters(values["a"], values["d"], values["alpha"], values["theta"])

    def _own_variable(self, var: str, variables: tuple[str, ...], path: DocPath) -> bool:
        if var in variables:
            return True
        if var in self.joint_vars:
            self.error(f"{var!r} is not a variable of this pair (its variables: "
                       f"{', '.join(variables) or 'none'})", path, key=True)
        else:
            self.error(self._not_a_variable(var, "variable"), path, key=True)
        return False

    def _not_a_variable(self, var: str, what: str) -> str:
        return f"{what} {var!r} is not a joint variable" + did_you_mean(var, self.joint_vars)

    def _resolve_limits(
        self, base: DocPath, pair: Any, variables: tuple[str, ...], constants: set[str]
    ) -> dict[str, tuple[sympy.Expr, sympy.Expr]]:
        limits = {}
        for var, (low, high) in pair.limits.items():
            path = (*base, "limits", var)
            if not self._own_variable(var, variables, path):
                continue
            if self.is_length_variable(var):
                for k, given in enumerate((low, high)):
                    self.check_length(given, (*path, k), f"a limit of {var!r} (a translation)")
            lo = self.expression(low, (*path, 0), constants, "joint limits")
            hi = self.expression(high, (*path, 1), constants, "joint limits")
            if lo.is_number and hi.is_number and lo.is_real and hi.is_real and bool(lo > hi):
                self.error(f"limits of {var!r}: min is larger than max", path)
            limits[var] = (lo, hi)
        return limits

    def resolve_drive(self) -> dict[str, sympy.Expr]:
        drive = {}
        time_ok = self.time_available()
        allowed = set(self.parameters) | ({TIME} if time_ok else set())
        what = "drive values (only simple parameters)"
        if self.doc.drive:
            self.remember(("drive",))
        for var, value in self.doc.drive.items():
            path: DocPath = ("drive", var)
            self.remember(path, key=True)
            if var not in self.joint_vars:
                self.error(self._not_a_variable(var, "drive:"), path, key=True)
                continue
            if self.is_length_variable(var):
                self.check_length(value, path, f"drive: {var!r} (a translation)")
            parsed = self.expression(value, path, allowed, what)
            if time_ok and TIME in lexpr.free_names(parsed):
                self.time_drive[var] = parsed
                parsed = parsed.xreplace({lexpr.symbol(TIME): sympy.S.Zero})
            drive[var] = parsed
        return drive

    def time_available(self) -> bool:
        """``t`` means the time unless the model names something ``t``."""
        return TIME not in (set(self.parameters) | set(self.derived) | set(self.joint_vars)
                            | set(self.implicit_vars))

    def resolve_rates(self) -> dict[str, sympy.Expr]:
        """``rates:``: driving velocities of joint variables (expressions of parameters)."""
        rates = {}
        allowed = self.constants()
        for var, value in self.doc.rates.items():
            path: DocPath = ("rates", var)
            self.remember(path, key=True)
            if var not in self.joint_vars:
                self.error(self._not_a_variable(var, "rates:"), path, key=True)
                continue
            if var in self.time_drive:
                self.error(f"{var!r} is driven by a function of the time t in drive:; its rate "
                           "is that function's derivative", path, key=True)
                continue
            if self.is_length_variable(var):
                self.check_length(value, path, f"rates: {var!r} (a translation's speed)")
            rates[var] = self.expression(value, path, allowed,
                                         "rates (only parameters and derived names)")
        return rates

    def resolve_freeze(self) -> tuple[str, ...]:
        seen: set[str] = set()
        for i, var in enumerate(self.doc.freeze):
            path: DocPath = ("freeze", i)
            self.remember(path)
            if var in seen:
                self.error(f"{var!r} is frozen twice", path)
            elif var not in self.joint_vars:
                self.error(self._not_a_variable(var, "freeze:"), path)
            seen.add(var)
        return tuple(self.doc.freeze)

    def resolve_actuated(self, freeze: tuple[str, ...]) -> tuple[str, ...] | None:
        """``actuated:``: joint variables, each once, none of them frozen."""
        if self.doc.actuated is None:
            return None
        self.remember(("actuated",))
        seen: set[str] = set()
        for i, var in enumerate(self.doc.actuated):
            path: DocPath = ("actuated", i)
            self.remember(path)
            if var in seen:
                self.error(f"{var!r} is listed twice in actuated:", path)
            elif var not in self.joint_vars:
                self.error(self._not_a_variable(var, "actuated variable"), path)
            elif var in freeze:
                self.error(f"{var!r} is both actuated and frozen (freeze:); an actuated "
                           "variable drives the linkage, a frozen one stays at its drive: "
                           "value", path)
            seen.add(var)
        return tuple(self.doc.actuated)

    def resolve_drive_by(self) -> DriveBy | None:
        """``drive_by: {link, base}``: two different links of the model."""
        spec = self.doc.drive_by
        if spec is None:
            return None
        where = self.remember(("drive_by",))
        base = spec.base if spec.base is not None else self.doc.ground
        for key, name in (("link", spec.link), ("base", base)):
            if name not in self.links:
                path: DocPath = ("drive_by", key) if key == "link" or spec.base else (
                    "drive_by",)
                self.error(f"drive_by {key} {name!r} is not a link of the model"
                           + did_you_mean(name, self.links), path)
        if base == spec.link:
            self.error(f"drive_by: the link and its base are the same link ({base!r})",
                       ("drive_by",))
        return DriveBy(spec.link, base, where)

    def check_workbench(self) -> None:
        doc = self.doc
        if doc.ground == doc.workbench:
            self.error(f"ground and workbench must be different links (both {doc.ground!r})",
                       ("workbench",))
        used = any(
            doc.workbench in (self._link_of(p.lower), self._link_of(p.upper)) for p in doc.pairs
        ) or any(a.base_link in (None, doc.workbench) for a in doc.attach)
        if not used:
            data = self.source.data
            path: DocPath = ("workbench",) if "workbench" in data else (
                ("pairs",) if "pairs" in data else ())
            self.error(f"the workbench {doc.workbench!r} is used by no pair and no attachment",
                       path, key=bool(path))

    def resolve_geometry(self) -> dict[str, tuple[GeometryItem, ...]]:
        """Every link's geometry items with their expressions parsed (names checked)."""
        constants = self.constants()
        what = "geometry (only parameters and derived names)"
        out: dict[str, tuple[GeometryItem, ...]] = {}
        for link, items in self.doc.geometry.items():
            self.remember(("geometry", link), key=True)
            if link not in self.links:
                self.error(f"geometry for unknown link {link!r}"
                           + did_you_mean(link, self.links), ("geometry", link), key=True)
            out[link] = tuple(self._geometry_item(item, ("geometry", link, i), constants, what)
                              for i, item in enumerate(items))
        return out

    def _geometry_item(self, item: Any, path: DocPath, constants: set[str],
                       what: str) -> GeometryItem:
        prim = item.primitive
        if prim == "mesh":
            self._check_mesh(item.mesh, (*path, prim))
        if item.transform is not None:
            self.transform(item.transform, (*path, "transform"), constants, what)
        data: dict[str, Any] = {}
        for key, value in item.model_dump(exclude_none=True).items():
            where = (*path, key)
            if key == "mesh":
                data[key] = value
            elif key == "color":
                data[key] = color_rgb(value)
            else:
                data[key] = self._parsed_leaves(value, where, constants, what)
        return GeometryItem(prim, frozen(data), self.loc(path), str(self.base_dir))

    def _parsed_leaves(self, value: Any, path: DocPath, constants: set[str], what: str) -> Any:
        """``value`` with every expression leaf parsed (rotation axis names kept)."""
        if isinstance(value, dict):
            return {k: (v if k == "axis" and isinstance(v, str) else
                        self._parsed_leaves(v, (*path, k), constants, what))
                    for k, v in value.items()}
        if isinstance(value, list):
            return [self._parsed_leaves(v, (*path, i), constants, what)
                    for i, v in enumerate(value)]
        if isinstance(value, str):
            if _LENGTH_KEYS & set(path[3:]):
                self.check_length(value, path, f"geometry {'.'.join(map(str, path[3:]))}")
            return self.expression(value, path, constants, what)
        return value

    def _check_mesh(self, mesh: str, path: DocPath) -> None:
        if os.path.isabs(mesh) or mesh.startswith(("/", "\\")) or re.match(r"^[A-Za-z]:", mesh):
            self.error("mesh paths must be relative to the model file", path)
            return
        from linkc.files import node_kind

        try:  # a NUL byte, a name too long, a symlink loop: located errors
            base = self.base_dir.resolve()
            target = (base / mesh).resolve()
            inside = target == base or base in target.parents
            kind = node_kind(target) if inside else None
        except (OSError, ValueError, RuntimeError) as exc:
            reason = getattr(exc, "strerror", None) or str(exc)
            self.error(f"mesh path {quote(mesh)} cannot be used: {reason}", path)
            return
        if not inside:
            self.error(f"mesh path {quote(mesh)} leaves the model's folder", path)
        elif kind == "missing":
            self.error(f"mesh file {quote(mesh)} does not exist (relative to {str(base)!r})", path)
        elif kind is not None:
            self.error(f"mesh file {quote(mesh)} is {kind}, not a regular file", path)

    def resolve_motions(self) -> dict[str, ResolvedMotion]:
        """Every motion with its expressions parsed (names checked) and located."""
        out: dict[str, ResolvedMotion] = {}
        for name, motion in self.doc.motions.items():
            base: DocPath = ("motions", name)
            self.remember(base, key=True)
            keyframes, key_locs, value_locs = [], [], []
            for k, frame in enumerate(motion.keyframes):
                values, keys, locs = {}, {}, {}
                for var, value in frame.items():
                    path = (*base, "keyframes", k, var)
                    keys[var], locs[var] = self.key_loc(path), self.loc(path)
                    if var not in self.joint_vars:
                        self.error(self._not_a_variable(var, "keyframe variable"), path, key=True)
                    if self.is_length_variable(var):
                        self.check_length(value, path, f"keyframe {var!r} (a translation)")
                    values[var] = self.expression(value, path, set(self.parameters),
                                                  "keyframe values (only simple parameters)")
                keyframes.append(frozen(values))
                key_locs.append(frozen(keys))
                value_locs.append(frozen(locs))
            self._check_resolution(motion, base)
            out[name] = ResolvedMotion(
                name=name, keyframes=tuple(keyframes),
                resolution=tuple(motion.resolution) if isinstance(motion.resolution, list)
                else motion.resolution,
                trace=self._traces(motion, base), cycle_time=self._cycle_time(motion, base),
                location=self.loc(base),
                keyframe_locations=tuple(self.loc((*base, "keyframes", k))
                                         for k in range(len(motion.keyframes))),
                key_locations=tuple(key_locs), value_locations=tuple(value_locs),
                resolution_location=self.loc((*base, "resolution")),
                cycle_time_location=self.loc((*base, "cycle_time")),
            )
        return out

    def _check_resolution(self, motion: Any, base: DocPath) -> None:
        segments = len(motion.keyframes) - 1
        if isinstance(motion.resolution, list) and len(motion.resolution) != segments:
            self.error(f"resolution lists {len(motion.resolution)} counts for {segments}"
                       f" keyframe segment{'' if segments == 1 else 's'}",
                       (*base, "resolution"))
        self._check_frames(motion.resolution, segments, (*base, "resolution"))

    def _check_frames(self, resolution: Any, segments: int, path: DocPath) -> None:
        """The frames a motion's resolution asks for must fit the budget."""
        if isinstance(resolution, list):
            intervals = sum(r for r in resolution if isinstance(r, int))
        elif isinstance(resolution, int):
            intervals = resolution * max(segments, 0)
        else:
            return
        try:
            budgets.check_frames(intervals + 1, self.loc(path))
        except SemanticError as error:
            self.diagnostics.extend(error.diagnostics)

    def _traces(self, motion: Any, base: DocPath) -> tuple[TracePoint, ...]:
        out = []
        for t, trace in enumerate(motion.trace):
            if trace.link not in self.links:
                self.error(f"trace of unknown link {trace.link!r}"
                           + did_you_mean(trace.link, self.links), (*base, "trace", t, "link"))
            point = tuple(self.expression(v, (*base, "trace", t, "point", k), self.constants(),
                                          "trace points") for k, v in enumerate(trace.point))
            out.append(TracePoint(trace.link, point, self.loc((*base, "trace", t))))
        return tuple(out)

    def _cycle_time(self, motion: Any, base: DocPath) -> sympy.Expr | None:
        if motion.cycle_time is None:
            return None
        ct = self.expression(motion.cycle_time, (*base, "cycle_time"), set(self.parameters),
                             "cycle_time")
        if ct.is_number and ct.is_real and bool(ct <= 0):
            self.error("cycle_time must be positive (seconds)", (*base, "cycle_time"))
        elif ct.is_number and ct.is_real and bool(ct > budgets.MAX_CYCLE_TIME):
            self.error(f"cycle_time must be at most {budgets.MAX_CYCLE_TIME:g} seconds",
                       (*base, "cycle_time"))
        return ct

    def declare_common_variables(self) -> None:
        """Common names of attachments that are not parameters here are joint variables
        brought by the attachment (drive:, motions: and expect: may name them)."""
        for attachment in self.doc.attach:
            for name in attachment.common:
                if name not in self.parameters and name not in self.derived and \
                        name not in self.implicit_vars:
                    self.joint_vars.setdefault(name, -1)

    def check_attach(self) -> None:
        for i, attachment in enumerate(self.doc.attach):
            self.remember(("attach", i))
            if attachment.placement is not None:
                steps = attachment.placement
                for k, step in enumerate(steps if isinstance(steps, list) else [steps]):
                    self._check_step(step, ("attach", i, "placement", k)
                                     if isinstance(steps, list) else ("attach", i, "placement"))

    def resolve_expect(self) -> Expectations | None:
        expect = self.doc.expect
        if expect is None:
            return None
        where = self.remember(("expect",))
        locations = {}
        data = self.source.data.get("expect", {})
        for key in ("mobility", "loops", "driving_variables", "mode", "variables",
                    "tolerance"):
            if key in data:
                locations[key] = self.remember(("expect", key))
        problems: list[Diagnostic] = []
        if expect.driving_variables is not None:
            for i, var in enumerate(expect.driving_variables):
                where_i = self.loc(("expect", "driving_variables", i))
                if var not in self.joint_vars:
                    problems.append(Diagnostic(
                        self._not_a_variable(var, "expected driving variable"), where_i))
                elif var in expect.driving_variables[:i]:
                    problems.append(Diagnostic(
                        f"expected driving variable {var!r} is named twice", where_i))
        values = {}
        for var, value in expect.variables.items():
            path: DocPath = ("expect", "variables", var)
            locations[f"variables.{var}"] = self.remember(path, key=True)
            if var not in self.joint_vars:
                problems.append(Diagnostic(self._not_a_variable(var, "expected variable"),
                                           self.key_loc(path)))
                continue
            if self.is_length_variable(var):
                self.check_length(value, path, f"expected {var!r} (a translation)")
            values[var] = self.expression(value, path, set(self.parameters),
                                          "expected values (only simple parameters)")
        return Expectations(
            mobility=expect.mobility,
            loops=expect.loops,
            driving_variables=(tuple(expect.driving_variables)
                               if expect.driving_variables is not None else None),
            location=where,
            locations=locations,
            mode=expect.mode,
            variables=values,
            tolerance=1e-4 if expect.tolerance is None else float(expect.tolerance),
            problems=tuple(problems),
        )


#: geometry keys whose values are lengths (sizes and coordinates)
_LENGTH_KEYS = frozenset({"length", "r1", "r2", "width", "radius", "height", "size", "points",
                          "thickness"})


def _base_dir(source: Any) -> Path:
    path = Path(str(source.path))
    if path.is_file():
        return path.parent
    return Path.cwd()


def resolve(doc: Document, source: Any, *, base_dir: str | os.PathLike[str] | None = None,
            keep_expect_problems: bool = False,
            expect_problems: Iterable[Diagnostic] = ()) -> ResolvedModel:
    """Resolve a validated ``doc`` loaded from ``source`` (a ``linkc.source.SourceDocument``),
    its own content only: ``attach:`` entries are checked here and inlined by
    :mod:`linkc.compiler.load`. ``base_dir`` is the folder that mesh paths and attached
    models are relative to (default: the model file's folder). Raises
    :class:`SemanticError` with every problem found; with ``keep_expect_problems`` (``linkc
    check``) problems of the ``expect:`` block alone are kept on ``expect.problems`` instead,
    to be reported with the expectations that can still be compared (``expect_problems``:
    the schema's, of entries the validation left out; see
    :func:`linkc.schema.validate.validate_keeping_expect`).
    """
    r = _Resolver(doc, source, Path(base_dir) if base_dir is not None else _base_dir(source))
    r.remember(("name",))
    r.declare_names()
    r.declare_common_variables()
    params, derived = r.resolve_parameters()
    placement = r.transform(doc.placement, ("placement",), r.constants(),
                            "the placement (only parameters and derived names)")
    if doc.placement is not None:
        r.remember(("placement",))
    if "units" in doc.model_fields_set:  # exporters of robot formats then write metres
        r.remember(("units",))
    implicit = r.resolve_implicit()
    pairs = r.resolve_pairs()
    drive = r.resolve_drive()
    freeze = r.resolve_freeze()
    actuated = r.resolve_actuated(freeze)
    rates = r.resolve_rates()
    r.check_workbench()
    geometry = r.resolve_geometry()
    motions = r.resolve_motions()
    r.check_attach()
    expect = r.resolve_expect()
    if expect is not None and expect_problems:
        expect = replace(expect, problems=(*expect_problems, *expect.problems))
    drive_by = r.resolve_drive_by()
    expect_problems = list(expect.problems) if expect is not None else []
    if r.diagnostics or (expect_problems and not keep_expect_problems):
        unique = list(dict.fromkeys(r.diagnostics + expect_problems))
        unique.sort(key=lambda d: (d.location.line, d.location.column))
        raise SemanticError(diagnostics=unique)
    model = ResolvedModel(
        name=doc.name,
        path=str(source.path),
        ground=doc.ground,
        workbench=doc.workbench,
        placement=placement,
        length_unit=doc.units.length,
        parameters=params,
        derived=derived,
        implicit=implicit,
        pairs=pairs,
        drive=drive,
        freeze=freeze,
        expect=expect,
        geometry=frozen(geometry),
        motions=frozen(motions),
        locations=r.locations,
        rates=rates,
        time_drive=dict(r.time_drive),
        length_parameters=r.length_parameters(),
        actuated=actuated,
        drive_by=drive_by,
    )
    return model
