"""Format v1 of linkc model files as pydantic models (pipeline stage 2: the document).

Every model forbids unknown keys (reported with a "did you mean" suggestion). Values that
are expressions are kept as strings or numbers; names are checked for shape only. Unions
use callable discriminators whose tags (``"transform-step"``, ...) appear in pydantic's
error locations; :mod:`linkc.schema.validate` strips them when locating errors.
"""

from __future__ import annotations

import difflib
from typing import Annotated, Any, Literal

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    ValidationError,
    model_validator,
)
from pydantic_core import InitErrorDetails, PydanticCustomError

from linkc.schema.types import (
    ColorName,
    Expr,
    Identifier,
    JointTypeName,
    Limit,
    LinkName,
    Matrix4,
    Vector3,
)

LENGTH_UNITS = ("mm", "cm", "m", "in", "ft")
PRIMITIVE_KEYS = (
    "link_shape",
    "box",
    "cylinder",
    "sphere",
    "polygon",
    "polyline",
    "mesh",
    "marker",
)


def _builtin_error_types() -> frozenset[str]:
    import typing

    from pydantic_core import core_schema

    return frozenset(typing.get_args(core_schema.ErrorType))


_BUILTIN_ERRORS = _builtin_error_types()


def _as_init_error(err: Any) -> InitErrorDetails:
    """Re-create a pydantic error (from ``ValidationError.errors()``) for re-raising."""
    kind = err["type"]
    if kind in _BUILTIN_ERRORS:
        details: InitErrorDetails = {"type": kind, "loc": err["loc"], "input": err["input"]}
        if "ctx" in err:
            details["ctx"] = err["ctx"]
        return details
    return {
        "type": PydanticCustomError(kind, err["msg"].replace("{", "(").replace("}", ")")),
        "loc": err["loc"],
        "input": err["input"],
    }


class Strict(BaseModel):
    """Base of all format v1 models: strict types, unknown keys are errors with a hint."""

    model_config = ConfigDict(extra="forbid", strict=True, populate_by_name=False, frozen=True)

    @model_validator(mode="wrap")
    @classmethod
    def _suggest_keys(cls, data: Any, handler: Any) -> Any:
        try:
            return handler(data)
        except ValidationError as error:
            errors = error.errors()
            if not any(e["type"] == "extra_forbidden" and len(e["loc"]) == 1 for e in errors):
                raise
            keys = sorted(f.alias or n for n, f in cls.model_fields.items())
            out: list[InitErrorDetails] = []
            for err in errors:
                if err["type"] == "extra_forbidden" and len(err["loc"]) == 1:
                    key = str(err["loc"][0])
                    match = difflib.get_close_matches(key, keys, n=1, cutoff=0.6)
                    allowed = ", ".join(keys)
                    hint = f"; did you mean {match[0]!r}?" if match else f" (allowed: {allowed})"
                    msg = f"unknown key {key[:60]!r}{hint}".replace("{", "(").replace("}", ")")
                    kind = PydanticCustomError("unknown_key", msg)
                    out.append({"type": kind, "loc": err["loc"], "input": err["input"]})
                else:
                    out.append(_as_init_error(err))
            raise ValidationError.from_exception_data(error.title, out) from None


# ---------------------------------------------------------------- transforms


class Rotation(Strict):
    """A rotation by ``angle`` about ``axis``."""

    axis: Annotated[
        Annotated[Literal["x", "y", "z"], Tag("axis-name")] | Annotated[Vector3, Tag("axis-list")],
        Discriminator(lambda v: "axis-list" if isinstance(v, list) else "axis-name"),
    ] = Field(description="Rotation axis: x, y, z or a vector [x, y, z] (normalised).")
    angle: Expr = Field(description="Rotation angle (radians; use 30deg for degrees).")


class TransformStep(Strict):
    """One homogeneous transform. Either ``translate`` and/or ``rotate`` (rotation then
    translation as one matrix [[R, t], [0, 1]]), or ``origin`` and ``z``
    (MakeHomogenousMatrix[o, z]), or ``matrix``."""

    model_config = ConfigDict(
        json_schema_extra={
            "anyOf": [
                {"required": ["translate"]},
                {"required": ["rotate"]},
                {"required": ["origin", "z"]},
                {"required": ["matrix"]},
            ]
        }
    )

    translate: Vector3 | None = Field(None, description="Translation vector [x, y, z].")
    rotate: Rotation | None = Field(None, description="Rotation {axis, angle}, applied first.")
    origin: Vector3 | None = Field(None, description="Origin of the frame (with z).")
    z: Vector3 | None = Field(None, description="Direction of the frame's z-axis (with origin).")
    matrix: Matrix4 | None = Field(None, description="A full 4x4 homogeneous matrix.")

    @model_validator(mode="after")
    def _one_form(self) -> TransformStep:
        given = {k for k in ("translate", "rotate", "origin", "z", "matrix") if getattr(self, k)}
        forms = [{"translate"}, {"rotate"}, {"translate", "rotate"}, {"origin", "z"}, {"matrix"}]
        if given not in forms:
            raise PydanticCustomError(
                "transform",
                "a transform takes translate and/or rotate, or origin with z, or matrix",
            )
        return self


Transform = Annotated[
    Annotated[TransformStep, Tag("transform-step")]
    | Annotated[list[TransformStep], Tag("transform-list")],
    Discriminator(lambda v: "transform-list" if isinstance(v, list) else "transform-step"),
    Field(description="A homogeneous transform, or a list of them composed left to right."),
]


# ---------------------------------------------------------------- pairs


class LinkMarker(Strict):
    """A link with its joint marker (in the link's LLRF)."""

    link: LinkName = Field(description="Link name.")
    marker: Transform | None = Field(None, description="Joint marker in the link's LLRF.")


Endpoint = Annotated[
    Annotated[LinkName, Tag("endpoint-name")] | Annotated[LinkMarker, Tag("endpoint-mapping")],
    Discriminator(lambda v: "endpoint-name" if isinstance(v, str) else "endpoint-mapping"),
    Field(description="A link name, or {link: name, marker: transform}."),
]


class InPlace(Strict):
    """In-place (pre-assembled) pair: both LLRFs and the joint marker in one common frame."""

    lower_frame: Transform = Field(description="LLRF of the lower link in the common frame.")
    upper_frame: Transform = Field(description="LLRF of the upper link in the common frame.")
    joint: Transform = Field(description="The joint marker in the common frame.")


class DenavitHartenberg(Strict):
    """Denavit-Hartenberg parameters, Rz(theta) Tz(d) Tx(a) Rx(alpha)."""

    a: Expr = Field(0, description="Link length a (along x).")
    d: Expr | None = Field(
        None, description="Offset d (along z); the joint variable of a translational pair."
    )
    alpha: Expr = Field(0, description="Twist alpha (about x).")
    theta: Expr | None = Field(
        None, description="Angle theta (about z); the joint variable of a rotational pair."
    )


class EnforceDOF(Strict):
    """EnforceDOF: the relative rotational and translational freedoms to assume."""

    rotation: int = Field(ge=0, le=3, description="Rotational freedoms (0-3).")
    translation: int = Field(ge=0, le=3, description="Translational freedoms (0-3).")


class Pair(Strict):
    """A kinematic pair between a lower and an upper link."""

    #: a registered joint type or alias (linkc.joint_types); the JSON Schema lists them
    type: JointTypeName
    name: LinkName | None = Field(None, description="Pair name; default <Type>Joint-<n>.")
    variables: list[Identifier] = Field(
        default_factory=list, description="Joint variables, as many as the joint's freedoms."
    )
    lower: Endpoint
    upper: Endpoint
    in_place: InPlace | None = Field(None, description="In-place definition (common frame).")
    dh: DenavitHartenberg | None = Field(None, description="Denavit-Hartenberg definition.")
    limits: dict[Identifier, Limit] = Field(
        default_factory=dict, description="Joint limits: variable -> [min, max]."
    )
    pose: dict[Identifier, Expr] = Field(
        default_factory=dict, description="JointPose offsets: variable -> offset."
    )
    loop_variables: list[Identifier] | None = Field(
        None, description="CandidateLoopVariables of a loop-closing pair, in order of preference."
    )
    locking: bool = Field(False, description="LockingEnabled: allow the mobility to drop to 0.")
    enforce_dof: EnforceDOF | None = Field(None, description="EnforceDOF of the pair.")


class Implicit(Strict):
    """Implicit derived parameters (DerivedParametersB)."""

    variables: list[Identifier] = Field(min_length=1, description="The implicit variables.")
    equations: list[Annotated[str, Field(min_length=1)]] = Field(
        min_length=1, description='Equations "lhs = rhs" that determine the variables.'
    )


# ---------------------------------------------------------------- geometry


class LinkShape(Strict):
    """LinkShape: a bar of ``length`` with end radii ``r1``, ``r2`` and ``width``."""

    length: Expr = Field(description="Distance between the two end centres.")
    r1: Expr = Field(1, description="Radius at the first end.")
    r2: Expr = Field(1, description="Radius at the second end.")
    width: Expr = Field(1, description="Thickness along z.")


class Box(Strict):
    """A box."""

    size: Vector3 = Field(description="Edge lengths [x, y, z] (centred at the origin).")


class Cylinder(Strict):
    """A cylinder along z."""

    radius: Expr = Field(description="Radius.")
    height: Expr = Field(description="Height along z.")


class Sphere(Strict):
    """A sphere."""

    radius: Expr = Field(description="Radius.")


class Polygon(Strict):
    """A planar polygon through its points."""

    points: list[Vector3] = Field(min_length=3, description="Vertices (at least 3).")


class Polyline(Strict):
    """A polyline through its points: a line, or a tube (a solid) of ``radius``."""

    points: list[Vector3] = Field(min_length=2, description="Points (at least 2).")
    radius: Expr | None = Field(None, description="Draw a tube of this radius (rounded at "
                                "the inner points) instead of a line.")


class MarkerShape(Strict):
    """An axis triad (x red, y green, z blue)."""

    size: Expr = Field(1, description="Axis length of the triad.")


Color = Annotated[
    Annotated[ColorName, Tag("color-name")]
    | Annotated[
        list[Annotated[float, Field(ge=0, le=1, strict=False)]],
        Tag("color-list"),
        Field(min_length=3, max_length=3),
    ],
    Discriminator(lambda v: "color-list" if isinstance(v, list) else "color-name"),
    Field(description="A CSS/X11 colour name, #rrggbb, or [r, g, b] in 0..1."),
]

Scale = Annotated[
    Annotated[Expr, Tag("scale-expr")] | Annotated[Vector3, Tag("scale-list")],
    Discriminator(lambda v: "scale-list" if isinstance(v, list) else "scale-expr"),
    Field(description="Uniform scale, or [sx, sy, sz]."),
]


class GeometryItem(Strict):
    """One shape of a link: exactly one primitive key plus placement and appearance."""

    model_config = ConfigDict(
        json_schema_extra={"oneOf": [{"required": [k]} for k in PRIMITIVE_KEYS]}
    )

    link_shape: LinkShape | None = Field(None, description="LinkShape bar.")
    box: Box | None = Field(None, description="A box.")
    cylinder: Cylinder | None = Field(None, description="A cylinder along z.")
    sphere: Sphere | None = Field(None, description="A sphere.")
    polygon: Polygon | None = Field(None, description="A planar polygon.")
    polyline: Polyline | None = Field(None, description="A polyline.")
    mesh: Annotated[str, Field(min_length=1)] | None = Field(
        None, description="Mesh file (STL/OBJ/PLY/GLB) relative to the model file."
    )
    marker: MarkerShape | None = Field(None, description="An axis triad.")
    transform: Transform | None = Field(None, description="PlaceShape transform in the LLRF.")
    scale: Scale | None = Field(None, description="Uniform scale, or [sx, sy, sz].")
    color: Color | None = Field(
        None, description="A CSS/X11 colour name, #rrggbb, or [r, g, b] in 0..1."
    )
    opacity: float | None = Field(None, ge=0, le=1, strict=False, description="Opacity 0..1.")

    @model_validator(mode="after")
    def _one_primitive(self) -> GeometryItem:
        given = [k for k in PRIMITIVE_KEYS if getattr(self, k) is not None]
        if len(given) != 1:
            raise PydanticCustomError(
                "geometry",
                "a geometry item needs exactly one of " + ", ".join(PRIMITIVE_KEYS)
                + (f" (got {', '.join(given)})" if given else ""),
            )
        return self

    @property
    def primitive(self) -> str:
        """The primitive key of this item (e.g. ``"box"``)."""
        return next(k for k in PRIMITIVE_KEYS if getattr(self, k) is not None)


# ---------------------------------------------------------------- motions, attach, expect


class Trace(Strict):
    """A point of a link whose path is traced during a motion."""

    link: LinkName = Field(description="Link name.")
    point: Vector3 = Field(description="Point in the link's LLRF.")


Resolution = Annotated[
    Annotated[int, Tag("resolution-int"), Field(ge=1)]
    | Annotated[list[Annotated[int, Field(ge=1)]], Tag("resolution-list"), Field(min_length=1)],
    Discriminator(lambda v: "resolution-list" if isinstance(v, list) else "resolution-int"),
    Field(description="Frames per keyframe segment, or one count per segment."),
]


class Motion(Strict):
    """A motion: keyframes of driving variables, interpolated."""

    keyframes: list[dict[Identifier, Expr]] = Field(
        min_length=2, description="At least 2 keyframes, each variable -> value."
    )
    resolution: Resolution | None = Field(
        None, description="Frames per keyframe segment, or one count per segment."
    )
    trace: list[Trace] = Field(default_factory=list, description="Points to trace.")
    cycle_time: Expr | None = Field(None, description="Duration of the motion in seconds.")


class Attachment(Strict):
    """AttachLinkage: another model attached to a link of this one."""

    model: Annotated[str, Field(min_length=1)] = Field(description="Model file, relative path.")
    as_: Identifier = Field(alias="as", description="Instance name qualifying its names.")
    base_link: LinkName | None = Field(None, description="Link to attach to (default workbench).")
    placement: Transform | None = Field(None, description="Placement of the attached workbench.")
    absolute: bool = Field(False, description="Placement relative to Ground instead.")
    common: list[Identifier] = Field(
        default_factory=list, description="Names shared with this model."
    )
    parameters: dict[Identifier, Expr] = Field(
        default_factory=dict, description="Parameter overrides of the instance."
    )


class Expect(Strict):
    """Assertions checked by ``linkc check`` after compiling."""

    mobility: int | None = Field(None, description="Expected mobility.")
    loops: int | None = Field(None, ge=0, description="Expected number of loops.")
    driving_variables: list[Identifier] | None = Field(
        None, description="Expected driving variables."
    )
    mode: int | None = Field(
        None, ge=0, description="Expected assembly mode of the drive: pose (its index in "
        "`linkc modes` at the drive: values)."
    )
    variables: dict[Identifier, Expr] = Field(
        default_factory=dict, description="Expected joint variable values of the assembled "
        "drive: pose: variable -> value (within tolerance)."
    )
    tolerance: float | None = Field(
        None, gt=0, strict=False, description="Tolerance of expect.variables (radians for "
        "angles, model lengths for lengths; default 1e-4)."
    )


class DriveBy(Strict):
    """The inverse linkage: the placement of ``link`` in the frame of ``base`` drives the
    model (``pose --target SPEC``, ``animate --target-keyframe SPEC``)."""

    link: LinkName = Field(description="The link whose placement is the target.")
    base: LinkName | None = Field(None, description="The frame of the target (default: Ground).")


class Units(Strict):
    """Units of the model's lengths."""

    length: Literal[LENGTH_UNITS] = Field(  # type: ignore[valid-type]
        "mm", description="Length unit of the model."
    )


def _format_version(value: Any) -> Any:
    """``linkc:`` is the integer 1: not ``true``, ``yes`` or ``1.0``, which equal 1 in Python
    and so pass ``Literal[1]`` (every other wrong value is left to it)."""
    if isinstance(value, bool | float):
        shown = "true" if value is True else "false" if value is False else repr(value)
        raise PydanticCustomError(
            "format_version", "'linkc' must be the integer 1 (the format version), not {value}",
            {"value": shown})
    return value


class Document(Strict):
    """A linkc model file, format v1."""

    model_config = ConfigDict(title="linkc model, format v1")

    linkc: Annotated[Literal[1], BeforeValidator(_format_version)] = Field(
        description="Format version; must be 1.")
    name: LinkName = Field(description="Linkage name.")
    units: Units = Field(default_factory=Units, description="Units of the model.")
    ground: LinkName = Field("Ground", description="Name of the Ground link.")
    workbench: LinkName = Field("Workbench", description="Name of the Workbench link.")
    placement: Transform | None = Field(None, description="Ground -> Workbench (PlaceLinkage).")
    parameters: dict[Identifier, Expr] = Field(
        default_factory=dict, description="Simple parameters: name -> value."
    )
    derived: dict[Identifier, Expr] = Field(
        default_factory=dict,
        description="Explicit derived parameters (may use parameters and earlier derived).",
    )
    implicit: list[Implicit] = Field(
        default_factory=list, description="Implicit derived parameters, solved with the loops."
    )
    freeze: list[Identifier] = Field(
        default_factory=list, description="Driving variables fixed at their drive: values."
    )
    actuated: list[Identifier] | None = Field(
        None, description="The actuated joint variables: exactly these (with freeze:) are "
        "the driving variables; the compiler chooses the loop variables to match."
    )
    drive_by: DriveBy | None = Field(
        None, description="Drive the linkage by a link's placement (the inverse linkage)."
    )
    pairs: list[Pair] = Field(default_factory=list, description="Kinematic pairs, in order.")
    drive: dict[Identifier, Expr] = Field(
        default_factory=dict,
        description=(
            "Initial values of joint variables (the assembly guess). A driving variable's "
            "value may be a function of the time t (\"omega*t\", as ReplaceDrivingVariables): "
            "t then becomes the only driver, the variable follows the function (its value at "
            "t = 0 is the assembly guess) and its rates are the function's time derivatives. "
            "t means time only when no parameter or variable is called t."
        ),
    )
    rates: dict[Identifier, Expr] = Field(
        default_factory=dict,
        description=(
            "Driving velocities ($DrivingVelocities): driving variable -> first time "
            "derivative (rad/s or length/s; parameters allowed). Default 1 for every "
            "driving variable; not allowed for variables driven by a function of t."
        ),
    )
    geometry: dict[LinkName, list[GeometryItem]] = Field(
        default_factory=dict, description="Shapes of each link, in its LLRF."
    )
    motions: dict[Identifier, Motion] = Field(default_factory=dict, description="Named motions.")
    attach: list[Attachment] = Field(default_factory=list, description="Attached models.")
    expect: Expect | None = Field(None, description="Assertions checked by linkc check.")
