"""The resolved model: a document whose names are checked and whose expressions are sympy.

This is the compiler's input (pipeline stage 3). It is produced by
:func:`linkc.compiler.resolve.resolve` from a validated :class:`linkc.schema.Document`.

Conventions
-----------
- Every symbol is made by :func:`linkc.expr.symbol` (``real=True``), so names compare equal.
- Matrices are 4x4 ``sympy.ImmutableMatrix`` homogeneous transforms whose entries may
  contain parameter symbols (never joint variables, except DH ``theta``/``d``).
- Joint markers are given in the LLRF of their link (in-place pairs are converted to
  markers by the resolver). ``T_lower_upper = M_lower · J(q) · inv(M_upper)``.
- Values (``parameters``, ``drive``) are sympy expressions of numbers and parameters only;
  angles in radians, lengths in model units.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import sympy

from linkc.compiler.immutable import frozen
from linkc.errors import Diagnostic, Location

__all__ = ["frozen"]  # re-exported for the resolver


@dataclass(frozen=True)
class DHParameters:
    """Denavit-Hartenberg pair ``Rz(theta) Tz(d) Tx(a) Rx(alpha)`` from lower to upper LLRF.

    The parameter named by the joint type's ``dh_parameter`` (``theta`` for a rotational
    pair, ``d`` for a translational one; :mod:`linkc.joint_types`) contains the joint
    variable symbol, possibly plus a constant offset (``theta: q1 + pi/2``).
    """

    a: sympy.Expr
    d: sympy.Expr
    alpha: sympy.Expr
    theta: sympy.Expr


@dataclass(frozen=True)
class ResolvedPair:
    """One kinematic pair, in definition order."""

    name: str
    type: str  # canonical joint type name (linkc.joint_types)
    variables: tuple[str, ...]
    lower: str  # lower link name
    upper: str  # upper link name
    lower_marker: sympy.ImmutableMatrix  # 4x4, joint marker in the lower link's LLRF
    upper_marker: sympy.ImmutableMatrix  # 4x4, joint marker in the upper link's LLRF
    dh: DHParameters | None = None  # set for DH pairs (markers are then identity)
    limits: dict[str, tuple[sympy.Expr, sympy.Expr]] = field(default_factory=dict)
    pose: dict[str, sympy.Expr] = field(default_factory=dict)  # JointPose offsets
    loop_variables: tuple[str, ...] | None = None  # CandidateLoopVariables, in order
    locking: bool = False
    enforce_dof: tuple[int, int] | None = None  # (rotation, translation)
    location: Location = Location()  # the pair's mapping in the source
    #: locations of the pair's keys (``"type"``, ``"variables"``, ``"loop_variables"``, ...)
    locations: dict[str, Location] = field(default_factory=dict)
    #: instance prefix for attached pairs ("" for the model's own), for graph clusters
    instance: str = ""


@dataclass(frozen=True)
class ImplicitBlock:
    """Implicit derived parameters (DerivedParametersB): ``equations`` (each ``expr == 0``)
    determine ``variables`` together with the loop-closure equations."""

    variables: tuple[str, ...]
    equations: tuple[sympy.Expr, ...]
    location: Location = Location()


@dataclass(frozen=True)
class Expectations:
    """``expect:`` assertions, checked by ``linkc check`` after compiling."""

    mobility: int | None = None
    loops: int | None = None
    driving_variables: tuple[str, ...] | None = None
    location: Location = Location()
    locations: dict[str, Location] = field(default_factory=dict)
    #: the assembly mode of the drive: pose (index in ``linkc modes``)
    mode: int | None = None
    #: variable -> expected value at the drive: pose (expression of simple parameters)
    variables: dict[str, sympy.Expr] = field(default_factory=dict)
    #: tolerance of ``variables`` (radians / model lengths)
    tolerance: float = 1e-4
    #: problems of the block itself (a name that is not a joint variable, a name given
    #: twice): errors of the model, reported by ``linkc check`` with every other mismatch
    problems: tuple[Diagnostic, ...] = ()


@dataclass(frozen=True)
class DriveBy:
    """``drive_by:``: the placement of ``link`` in the frame of ``base`` drives the model."""

    link: str
    base: str
    location: Location = Location()


@dataclass(frozen=True)
class Instance:
    """One attached model inlined into its host (AttachLinkage), for geometry and graphs.

    ``names`` maps every name of the attached model (links, parameters, derived names,
    variables) to its name in the host: qualified ``"<prefix>.<name>"``, the host's name for
    common names, the base link for the attachment's ground. ``model`` is the attached
    file's own resolved model (its geometry, source and folder), before inlining.
    """

    prefix: str  # full instance name ("piston2"; nested: "engine.piston2")
    model: Any  # ResolvedModel of the attached file
    names: dict[str, str]
    base_link: str  # host link the attachment's ground is glued to
    location: Location = Location()  # the attach: entry in the host file


@dataclass(frozen=True)
class GeometryItem:
    """One geometry item of a link, resolved: ``kind`` is its primitive (``link_shape``,
    ``box``, ``cylinder``, ``sphere``, ``polygon``, ``polyline``, ``mesh``, ``marker``);
    ``data`` the item as written with every expression parsed (sympy; plain numbers kept),
    colours as (r, g, b) in 0..1 and mesh paths as written, relative to ``base_dir``."""

    kind: str
    data: Mapping[str, Any]
    location: Location
    base_dir: str = "."


@dataclass(frozen=True)
class TracePoint:
    """A traced point of a motion: ``point`` (3 expressions) in the LLRF of ``link``."""

    link: str
    point: tuple[sympy.Expr, sympy.Expr, sympy.Expr]
    location: Location


@dataclass(frozen=True)
class ResolvedMotion:
    """A motion of ``motions:``: keyframes (joint variable -> expression of simple
    parameters), the resolution as written, traces and the cycle time (seconds), each
    with its location (``key_locations[k][var]``: where keyframe k names var)."""

    name: str
    keyframes: tuple[Mapping[str, sympy.Expr], ...]
    resolution: int | tuple[int, ...] | None
    trace: tuple[TracePoint, ...]
    cycle_time: sympy.Expr | None
    location: Location
    keyframe_locations: tuple[Location, ...]
    key_locations: tuple[Mapping[str, Location], ...]
    value_locations: tuple[Mapping[str, Location], ...]
    resolution_location: Location
    cycle_time_location: Location


@dataclass(frozen=True)
class ResolvedModel:
    """A model with checked names and parsed expressions, attachments inlined."""

    name: str
    path: str  # display path of the source file
    ground: str
    workbench: str
    placement: sympy.ImmutableMatrix  # Ground -> Workbench, 4x4
    length_unit: str  # e.g. "mm"; exporters scale to metres
    parameters: dict[str, sympy.Expr]  # simple parameters, in file order
    derived: dict[str, sympy.Expr]  # explicit derived parameters, in dependency order
    implicit: tuple[ImplicitBlock, ...]
    pairs: tuple[ResolvedPair, ...]
    drive: dict[str, sympy.Expr]  # initial values of joint variables (assembly guess)
    freeze: tuple[str, ...]
    expect: Expectations | None
    #: geometry items per link (the model's own ``geometry:``), in file order
    geometry: Mapping[str, tuple[GeometryItem, ...]] = field(default_factory=dict)
    #: the model's ``motions:``, in file order
    motions: Mapping[str, ResolvedMotion] = field(default_factory=dict)
    #: location of each named entity: "parameters.l1", "pairs.3", "drive.theta1", ...
    locations: dict[str, Location] = field(default_factory=dict)
    #: driving velocities (``rates:``): variable -> expression of parameters (and derived)
    rates: dict[str, sympy.Expr] = field(default_factory=dict)
    #: time-driven variables (``drive: {q1: omega*t}``): variable -> expression of the time
    #: symbol ``t`` and simple parameters; ``drive`` then holds its value at t = 0
    time_drive: dict[str, sympy.Expr] = field(default_factory=dict)
    #: simple parameters used as lengths (in translations, sizes, dh a/d): an angle given
    #: to one (``--param l1=2deg``) is refused
    length_parameters: frozenset[str] = frozenset()

    #: attached instances (``attach:``, nested ones included), in attach order
    instances: tuple[Instance, ...] = ()
    #: ``actuated:``: the driving joint variables (None: the compiler chooses them)
    actuated: tuple[str, ...] | None = None
    #: ``drive_by:`` (the inverse linkage), or None
    drive_by: DriveBy | None = None

    def location_of(self, key: str) -> Location:
        """Best known location for ``key`` (falls back to the file)."""
        return self.locations.get(key, Location(self.path))
