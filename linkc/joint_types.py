"""The joint-type registry: one :class:`JointType` record per kinematic pair type.

Everything linkc knows about a joint type lives in its record: its name and aliases (the
schema's ``type:`` choices and the JSON Schema derive from them), its freedoms (the joint
variables, each an angle or a length) and the elementary motions they drive (the joint
transform ``J(q)``), the loop-closure equations on the relative marker pose ``E`` (the
well-conditioned *generated* rows and the *exclusions* that rule out their spurious roots),
the joint values that reproduce a relative pose, and whether the type fits the
Denavit-Hartenberg form. Adding a joint type is one :func:`register` call.

``J(q) = prod_k motion_k(coefficient_k * q[freedom_k])``: a helical joint
``Rz(q) Tz(pitch*q)`` is one freedom driving two motions. Angles in radians, lengths in model
units; ``E = inv(A) · B`` with A, B the lower and upper joint-marker frames (ALGORITHMS.md).

This module sits low in the layering (the schema imports it): it imports nothing of linkc but
:mod:`linkc.errors`, and numpy and sympy only inside the functions that need them.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from linkc.errors import Location, SemanticError

if TYPE_CHECKING:
    import numpy as np
    import sympy

#: kinds of freedoms and motions: a rotation (radians) or a translation (model length units)
KINDS = ("R", "T")
_AXES = "xyz"


class UnknownJointTypeError(SemanticError):
    """A joint type name that no registered :class:`JointType` has."""


@dataclass(frozen=True)
class Motion:
    """An elementary motion: ``kind`` ``"R"`` (rotation) or ``"T"`` (translation) about or
    along ``axis`` (0 = x, 1 = y, 2 = z) of the frame it acts in, by ``coefficient`` times
    the value that drives it (a pitch in length units per radian for a helical joint)."""

    kind: str
    axis: int
    coefficient: float = 1.0


@dataclass(frozen=True)
class Equation:
    """One closure equation ``E[i, j] = target``: ``group`` is ``"rotation"`` or
    ``"translation"`` (position entries, ``j == 3``), ``label`` a short human description."""

    i: int
    j: int
    group: str
    label: str
    target: float = 0.0


#: the Denavit-Hartenberg factors ``Rz(theta) Tz(d) Tx(a) Rx(alpha)`` in product order; a
#: joint whose single motion is one of the first two carries its variable in that parameter
DH_FACTORS: tuple[tuple[str, Motion], ...] = (
    ("theta", Motion("R", 2)),
    ("d", Motion("T", 2)),
    ("a", Motion("T", 0)),
    ("alpha", Motion("R", 0)),
)

#: joint values from a relative marker pose: ``e`` (..., 4, 4) -> one array (...) per freedom
ValuesFn = Callable[["np.ndarray"], "list[np.ndarray]"]
#: spurious-root test: ``e`` (N, 4, 4) -> (N,) bool
SpuriousFn = Callable[["np.ndarray"], "np.ndarray"]


@dataclass(frozen=True)
class JointType:
    """One kinematic pair type.

    ``freedoms``: the kind of each joint variable (``"R"`` angle, ``"T"`` length), in the
    order of the pair's ``variables``. ``motions``: ``(freedom index, Motion)`` in product
    order, ``J(q) = prod motion(coefficient * q[freedom])``. ``generated``: the closure rows
    (6 minus the freedoms, Jacobian of full rank at the solution), ``None`` for a type that
    cannot close a loop. ``exclusions``: the rows added for least squares (they exclude the
    flipped-axis roots of the generated rows). ``values``: joint values reproducing a
    relative pose ``E = J(q)`` (required to close loops). ``spurious``: the spurious-root
    test; by default a root is spurious where an exclusion with target 1 (a diagonal entry)
    is negative.
    """

    name: str
    freedoms: tuple[str, ...]
    motions: tuple[tuple[int, Motion], ...]
    generated: tuple[Equation, ...] | None
    exclusions: tuple[Equation, ...] = ()
    values: ValuesFn | None = None
    aliases: tuple[str, ...] = ()
    spurious: SpuriousFn | None = None

    def __post_init__(self) -> None:
        where = f"joint type {self.name!r}"
        if not self.name.isidentifier():
            raise ValueError(f"{where}: the name must be an identifier")
        if any(k not in KINDS for k in self.freedoms):
            raise ValueError(f"{where}: freedoms are 'R' or 'T', not {self.freedoms}")
        for k, mo in self.motions:
            if not 0 <= k < len(self.freedoms) or mo.kind not in KINDS or mo.axis not in (0, 1, 2):
                raise ValueError(f"{where}: bad motion {mo} of freedom {k}")
        if {k for k, _ in self.motions} != set(range(len(self.freedoms))):
            raise ValueError(f"{where}: every freedom must drive at least one motion")
        if self.generated is not None:
            if len(self.generated) != 6 - len(self.freedoms):
                raise ValueError(f"{where}: {len(self.freedoms)} freedoms need "
                                 f"{6 - len(self.freedoms)} generated closure rows, got "
                                 f"{len(self.generated)}")
            if self.values is None:
                raise ValueError(f"{where}: a type that closes loops needs values()")
        elif self.exclusions:
            raise ValueError(f"{where}: exclusions without generated rows")

    # ------------------------------------------------------------------ derived facts
    @property
    def closes_loops(self) -> bool:
        """Whether a pair of this type may close a loop (it has closure rows)."""
        return self.generated is not None

    @property
    def dof(self) -> tuple[int, int]:
        """(rotational, translational) freedoms."""
        return sum(k == "R" for k in self.freedoms), sum(k == "T" for k in self.freedoms)

    @property
    def periodic(self) -> tuple[bool, ...]:
        """Per freedom: whether the joint is the same at q and q + 2 pi (every motion it
        drives a rotation by +-q; not a helical joint, whose rotation also translates)."""
        return tuple(all(mo.kind == "R" and abs(mo.coefficient) == 1.0
                         for k, mo in self.motions if k == f)
                     for f in range(len(self.freedoms)))

    @property
    def full(self) -> tuple[Equation, ...]:
        """Rows without spurious roots (least-squares assembly): generated + exclusions."""
        if self.generated is None:
            raise ValueError(f"a {self.name} pair has no closure rows")
        return self.generated + self.exclusions

    @property
    def dh_parameter(self) -> str | None:
        """``"theta"`` or ``"d"``: the Denavit-Hartenberg parameter that carries the joint
        variable, when the joint is one unit rotation about or translation along z; else
        ``None`` (the type has no DH form)."""
        if len(self.freedoms) != 1 or len(self.motions) != 1:
            return None
        motion = self.motions[0][1]
        return next((name for name, m in DH_FACTORS[:2] if m == motion), None)

    # ------------------------------------------------------------------ computations
    def transform(self, values: Sequence[sympy.Expr]) -> sympy.Matrix:
        """``J(q)`` as a 4x4 sympy matrix, ``values`` one expression per freedom."""
        import sympy

        if len(values) != len(self.freedoms):
            raise ValueError(f"a {self.name} joint takes {len(self.freedoms)} values")
        m = sympy.eye(4)
        for k, motion in self.motions:
            m = m * symbolic_motion(motion, values[k])
        return m

    def values_from_transform(self, e: np.ndarray) -> np.ndarray:
        """Joint values reproducing a relative marker pose ``e`` (…, 4, 4) with
        ``e == J(q)``: shape (…, number of freedoms)."""
        import numpy as np

        if self.values is None:
            raise ValueError(f"a {self.name} joint has no values from a transform")
        out = self.values(e)
        if len(out) != len(self.freedoms):
            raise ValueError(f"values() of {self.name!r} gave {len(out)} values for "
                             f"{len(self.freedoms)} freedoms")
        return np.stack(out, axis=-1) if out else np.zeros(e.shape[:-2] + (0,))

    def is_spurious(self, e: np.ndarray) -> np.ndarray:
        """True where a solution ``e`` (N, 4, 4) of the generated rows is a spurious root
        (a flipped axis). Returns (N,) bool."""
        import numpy as np

        if self.spurious is not None:
            return self.spurious(e)
        diagonal = [(q.i, q.j) for q in self.exclusions if q.target == 1.0]
        if not diagonal:
            return np.zeros(e.shape[0], dtype=bool)
        if len(diagonal) == 1:
            i, j = diagonal[0]
            return e[:, i, j] < 0.0
        ii, jj = zip(*diagonal, strict=True)
        return np.any(e[:, list(ii), list(jj)] < 0.0, axis=1)


# ----------------------------------------------------------------------------- motions
def symbolic_motion(motion: Motion, value: sympy.Expr) -> sympy.Matrix:
    """4x4 sympy matrix of one elementary motion by ``coefficient * value``."""
    import sympy

    c = motion.coefficient
    if c != 1.0:
        k = sympy.Integer(int(c)) if float(c).is_integer() else sympy.Float(c)
        value = k * value
    m = sympy.eye(4)
    if motion.kind == "T":
        m[motion.axis, 3] = value
        return m
    cs, sn = sympy.cos(value), sympy.sin(value)
    i, j = [(1, 2), (2, 0), (0, 1)][motion.axis]
    m[i, i], m[i, j], m[j, i], m[j, j] = cs, -sn, sn, cs
    return m


def numeric_motion(motion: Motion, value: np.ndarray) -> np.ndarray:
    """Batched elementary motion by ``coefficient * value``: ``value`` (N,) -> (N, 4, 4)."""
    import numpy as np

    if motion.coefficient != 1.0:
        value = motion.coefficient * value
    n = value.shape[0]
    m = np.zeros((n, 4, 4))
    m[:, 0, 0] = m[:, 1, 1] = m[:, 2, 2] = m[:, 3, 3] = 1.0
    if motion.kind == "T":
        m[:, motion.axis, 3] = value
        return m
    c, s = np.cos(value), np.sin(value)
    i, j = [(1, 2), (2, 0), (0, 1)][motion.axis]
    m[:, i, i] = c
    m[:, i, j] = -s
    m[:, j, i] = s
    m[:, j, j] = c
    return m


# ----------------------------------------------------------------------------- registry
_REGISTRY: dict[str, JointType] = {}  # canonical name -> record, in registration order
_ALIASES: dict[str, str] = {}  # alias -> canonical name
_BUILTIN: set[str] = set()


def register(joint: JointType) -> JointType:
    """Add ``joint`` to the registry (its name and aliases must be new); returns it."""
    taken = [n for n in (joint.name, *joint.aliases) if n in _REGISTRY or n in _ALIASES]
    if taken or len(set(joint.aliases) | {joint.name}) != len(joint.aliases) + 1:
        raise ValueError(f"joint type name(s) already taken: {', '.join(taken) or joint.name}")
    _REGISTRY[joint.name] = joint
    for alias in joint.aliases:
        _ALIASES[alias] = joint.name
    return joint


def unregister(name: str) -> JointType:
    """Remove the (non built-in) joint type ``name`` and its aliases; returns its record."""
    if name in _BUILTIN:
        raise ValueError(f"the built-in joint type {name!r} cannot be unregistered")
    joint = _REGISTRY.pop(name, None)
    if joint is None:
        raise UnknownJointTypeError(f"unknown joint type {name!r}")
    for alias in joint.aliases:
        del _ALIASES[alias]
    return joint


def get(name: str, location: Location | None = None) -> JointType:
    """The record of joint type ``name`` (a canonical name or an alias). An unknown name is
    an :class:`UnknownJointTypeError` located at ``location``."""
    joint = _REGISTRY.get(_ALIASES.get(name, name))
    if joint is None:
        raise UnknownJointTypeError(
            f"unknown joint type {name!r}; the known types are {', '.join(names())}", location)
    return joint


def canonical(name: str) -> str:
    """The canonical name of joint type (or alias) ``name``."""
    return get(name).name


def registered() -> tuple[JointType, ...]:
    """Every registered joint type, in registration order."""
    return tuple(_REGISTRY.values())


def names() -> tuple[str, ...]:
    """The ``type:`` names a model may use: canonical names in registration order, then the
    aliases in the same order (the schema's choices)."""
    return (*_REGISTRY, *(a for jt in _REGISTRY.values() for a in jt.aliases))


def alias_note() -> str:
    """``"revolute = rotational, prismatic = translational"``: every alias and its type."""
    return ", ".join(f"{a} = {jt.name}" for jt in _REGISTRY.values() for a in jt.aliases)


def dh_types() -> tuple[str, ...]:
    """Canonical names of the types that have a Denavit-Hartenberg form."""
    return tuple(n for n, jt in _REGISTRY.items() if jt.dh_parameter is not None)


# ----------------------------------------------------------------------------- built-ins
def _position(*axes: int) -> tuple[Equation, ...]:
    return tuple(Equation(a, 3, "translation", f"marker origins coincide along {_AXES[a]}")
                 for a in axes)


_ZAXIS = (
    Equation(0, 2, "rotation", "z-axes aligned (x component)"),
    Equation(1, 2, "rotation", "z-axes aligned (y component)"),
)
_NOROT = (
    Equation(0, 1, "rotation", "no relative rotation (xy)"),
    Equation(0, 2, "rotation", "no relative rotation (xz)"),
    Equation(1, 2, "rotation", "no relative rotation (yz)"),
)
#: z-axes aligned, not opposite
_ZSAME = (Equation(2, 2, "rotation", "z-axes point the same way", 1.0),)
#: no relative rotation: the lower off-diagonal entries vanish and the diagonal is +1
_NOFLIP = (
    Equation(1, 0, "rotation", "no relative rotation (yx)"),
    Equation(2, 0, "rotation", "no relative rotation (zx)"),
    Equation(2, 1, "rotation", "no relative rotation (zy)"),
    *(Equation(k, k, "rotation", f"{_AXES[k]}-axes point the same way", 1.0) for k in range(3)),
)


def _z_angle(e: np.ndarray) -> np.ndarray:
    import numpy as np

    return np.arctan2(e[..., 1, 0], e[..., 0, 0])


def _spherical_values(e: np.ndarray) -> list[np.ndarray]:
    # R = Rz(a) Rx(b) Rz(c): R[2,2] = cos b, R[0,2] = sin a sin b, R[1,2] = -cos a sin b,
    # R[2,0] = sin b sin c, R[2,1] = sin b cos c
    import numpy as np

    r = e[..., :3, :3]
    b = np.arccos(np.clip(r[..., 2, 2], -1.0, 1.0))
    sb = np.sin(b)
    a = np.where(sb > 1e-12, np.arctan2(r[..., 0, 2], -r[..., 1, 2]),
                 np.arctan2(r[..., 1, 0], r[..., 0, 0]))
    c = np.where(sb > 1e-12, np.arctan2(r[..., 2, 0], r[..., 2, 1]), 0.0)
    return [a, b, c]


def _universal_values(e: np.ndarray) -> list[np.ndarray]:
    # R = Rz(a) Rx(b): first column (cos a, sin a, 0), last row (0, sin b, cos b)
    import numpy as np

    return [_z_angle(e), np.arctan2(e[..., 2, 1], e[..., 2, 2])]


_RZ, _RX, _TX, _TY, _TZ = (Motion("R", 2), Motion("R", 0), Motion("T", 0), Motion("T", 1),
                           Motion("T", 2))

BUILTIN_TYPES: tuple[JointType, ...] = (
    JointType("rotational", ("R",), ((0, _RZ),), _position(0, 1, 2) + _ZAXIS, _ZSAME,
              values=lambda e: [_z_angle(e)], aliases=("revolute",)),
    JointType("translational", ("T",), ((0, _TZ),), _position(0, 1) + _NOROT, _NOFLIP,
              values=lambda e: [e[..., 2, 3]], aliases=("prismatic",)),
    JointType("universal", ("R", "R"), ((0, _RZ), (1, _RX)),
              _position(0, 1, 2)
              + (Equation(2, 0, "rotation", "upper x-axis perpendicular to lower z-axis"),),
              values=_universal_values),
    JointType("planar", ("T", "T", "R"), ((0, _TX), (1, _TY), (2, _RZ)),
              _position(2) + _ZAXIS, _ZSAME,
              values=lambda e: [e[..., 0, 3], e[..., 1, 3], _z_angle(e)]),
    JointType("cylindrical", ("R", "T"), ((0, _RZ), (1, _TZ)), _position(0, 1) + _ZAXIS,
              _ZSAME, values=lambda e: [_z_angle(e), e[..., 2, 3]]),
    JointType("spherical", ("R", "R", "R"), ((0, _RZ), (1, _RX), (2, _RZ)),
              _position(0, 1, 2), values=_spherical_values),
    JointType("fixed", (), (), _position(0, 1, 2) + _NOROT, _NOFLIP, values=lambda e: []),
)

for _joint in BUILTIN_TYPES:
    register(_joint)
    _BUILTIN.add(_joint.name)
del _joint
