"""What the user drew and chose: the :class:`Project` and its parts (issue 4 part 7, issue 6).

A :class:`Project` holds the strokes (:mod:`photohair.io.stroke`) drawn on the side and top
views (paper Section 3: the hairline of Section 3.2, the example strands of Section 3.4, the
volume stroke and cut strokes of Section 3.5; issue 16: partings, root directions, ties, braids),
the optional push-back sphere in front of the face (Section 3.5), the build settings and, for photo
projects (paper Section 4, issue 6), the photo block: image path, registration, clicked landmarks
and hair colours.  Everything is a small frozen dataclass; edits are pure functions that return a
new project, so the app's undo stack can keep old ones.

Every value is checked on construction against the ranges of the format's JSON Schema
(:mod:`photohair.io.schema`), the same ranges the file loader applies, so a project in memory
and a project file accept the same values and the build can do what they accept.  The file side
(JSON, atomic saves, autosaves) is :mod:`photohair.io.project_file`.

Coordinates (docs/conventions.md): stroke points are side-view plane metres ``(u, v) = (z, y)``
or top-view plane metres ``(u, v) = (x, -z)``, +Y up, the face toward +Z; photo positions are
OpenCV pixels (x right, y down).
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Callable

from photohair.errors import ParameterError, StrokeError
from photohair.head.body import BodyPose
from photohair.io.checks import (_BAD, _Problems, _boolean, _check_photo_fields, _float_range,
                                 _int_at_least, _raise_if, _show, _vector)
from photohair.io.schema import limits
from photohair.io.stroke import (_SINGLE_KINDS, STROKE_KINDS, V1_STROKE_KINDS, VIEWS, Stroke,
                                 new_stroke_id)

__all__ = [
    "FORMAT_NAME", "FORMAT_VERSION", "MAX_FILE_BYTES", "STROKE_KINDS", "V1_STROKE_KINDS", "VIEWS",
    "Stroke", "FaceSphere", "Settings", "PhotoBlock", "Project", "new_stroke_id",
]

#: Value of the file's ``"format"`` key.
FORMAT_NAME = "photohair-project"
#: Version this photohair writes and the newest it reads (version 1 files are migrated on load).
FORMAT_VERSION = 2
#: Project files larger than this are refused before parsing (bytes).
MAX_FILE_BYTES = 50 * 1024 * 1024

# --------------------------------------------------------------------------------------------
# Dataclasses
# --------------------------------------------------------------------------------------------

def _check_sphere_fields(center, radius, enabled, path, problems):
    lo, hi, _ = limits("face_sphere.center_m")
    c = _vector(center, f"{path}.center_m", problems, 3,
                f"[x, y, z] finite numbers (metres) within {hi:g} m of the origin", lo, hi)
    r = _float_range(radius, f"{path}.radius_m", problems, *limits("face_sphere.radius_m"))
    e = _boolean(enabled, f"{path}.enabled", problems)
    return c, r, e


@dataclass(frozen=True)
class FaceSphere:
    """The spherical force field in front of the face that pushes long hair back (Section 3.5).

    Parameters
    ----------
    center_m : tuple of 3 floats
        Centre in world metres (+Y up, face toward +Z).
    radius_m : float
        Radius, metres (> 0).
    enabled : bool
        Whether the build uses it.
    """

    center_m: tuple
    radius_m: float
    enabled: bool = True

    def __post_init__(self) -> None:
        problems: _Problems = []
        c, r, e = _check_sphere_fields(self.center_m, self.radius_m, self.enabled,
                                       "FaceSphere", problems)
        _raise_if(problems, ParameterError, "invalid FaceSphere")
        object.__setattr__(self, "center_m", c)
        object.__setattr__(self, "radius_m", r)
        object.__setattr__(self, "enabled", e)


def _check_colour(value, path, problems):
    if value is None:
        return None
    return _vector(value, path, problems, 3, "null or [r, g, b] sRGB numbers in 0..1", 0.0, 1.0)


#: Strand models (photohair.sketch.infer_strand): the drawn shape held by inverse statics, or
#: the paper's constant-curvature strand fitted to the drawn span.
STRAND_MODELS = ("shape", "paper")


def _one_of(value, path, problems, choices):
    if isinstance(value, str) and value in choices:
        return value
    problems.append((path, f"expected one of {', '.join(map(repr, choices))}, got "
                           f"{_show(value)}"))
    return _BAD


def _setting_check(name: str) -> Callable[[Any, str, _Problems], Any]:
    """The checker of one setting, with the type and range of the JSON Schema."""
    lo, hi, low_open = limits(f"settings.{name}")
    kind = _schema_type(name)
    if kind == "integer":
        return lambda v, p, pr: _int_at_least(v, p, pr, lo, hi)
    return lambda v, p, pr: _float_range(v, p, pr, lo, hi, low_open=low_open)


def _schema_type(name: str) -> str | None:
    from photohair.io.schema import project_schema
    return project_schema()["properties"]["settings"]["properties"][name].get("type")


#: Upper limits of the count settings, from the schema (they stop a typo from exhausting memory).
MAX_GUIDES = limits("settings.guides")[1]
MAX_STRANDS = limits("settings.strands")[1]
MAX_ELEMENTS = limits("settings.elements")[1]

#: Validator of each setting: (value, json_path, problems) -> normalised value or _BAD.
#: Adding a setting = a field in Settings + its entry in the schema's "settings".
_SETTING_CHECKS: dict[str, Callable[[Any, str, _Problems], Any]] = {
    name: _setting_check(name) for name in
    ("guides", "strands", "seed", "strand_width_m", "clumping", "variation", "elements",
     "root_tilt_deg")}
_SETTING_CHECKS["hair_colour"] = _check_colour
_SETTING_CHECKS["strand_model"] = lambda v, p, pr: _one_of(v, p, pr, STRAND_MODELS)


@dataclass(frozen=True)
class Settings:
    """Build settings of a project (the ``"settings"`` block).

    Parameters
    ----------
    guides : int
        Number of physically solved guide strands (3 .. MAX_GUIDES; paper Section 3.3 roots).
    strands : int
        Number of interpolated render strands (1 .. MAX_STRANDS; issue 4 part 6).
    seed : int
        Seed of every random choice (roots, variation), 0 .. 2**63 - 1; same seed, same hair.
    hair_colour : tuple of 3 floats or None
        Manual sRGB colour in 0..1, or None for the photo's / the default colour.
    strand_width_m : float
        Render-strand width (diameter), metres, in (0, 0.01].
    clumping : float
        How much render strands gather toward their guides, 0..1.
    variation : float
        Relative random variation of render strands (length, offset), 0..1.
    elements : int
        Elements per guide strand in the rod model (2 .. MAX_ELEMENTS; Section 2).
    root_tilt_deg : float
        0..80 degrees.  0 clamps every strand along the scalp normal (the paper).  Larger values
        tilt each root's clamp direction toward the examples' drawn direction, interpolated like
        their parameters.  This is the paper's future-work remedy for short hair that would
        otherwise stand up.
    strand_model : str
        ``"shape"`` (default): each example strand holds its drawn shape (inverse statics)
        and each guide holds the examples' blended drawn shapes at its own root
        (docs/sketch.md).  ``"paper"``: the paper's strand with constant natural curvature and
        the stiffness fitted to the drawn span.

    Raises
    ------
    ParameterError
        A value out of range or of the wrong type; the message names the setting.

    Notes
    -----
    The ranges are the JSON Schema's (``photohair/io/schemas/project.schema.json``).  Adding a
    setting means adding a field here and its entry to the schema's ``settings``; files that
    lack it get the default, files with keys this version does not know are refused (they name the
    keys).
    """

    guides: int = 200
    strands: int = 10000
    seed: int = 0
    hair_colour: tuple | None = None
    strand_width_m: float = 6e-5
    clumping: float = 0.0
    variation: float = 0.05
    elements: int = 40
    root_tilt_deg: float = 0.0
    strand_model: str = "shape"

    def __post_init__(self) -> None:
        problems: _Problems = []
        for f in dataclasses.fields(self):
            v = _SETTING_CHECKS[f.name](getattr(self, f.name), f"Settings.{f.name}", problems)
            if v is not _BAD:
                object.__setattr__(self, f.name, v)
        _raise_if(problems, ParameterError, "invalid Settings")


@dataclass(frozen=True)
class PhotoBlock:
    """The photo a project is traced over (paper Section 4, issue 6).

    Parameters
    ----------
    image : str
        Path of the photograph (absolute in memory once loaded; relative to the project file in
        the file).
    registration : dict or None
        The similarity side-view metres -> photo pixels of docs/conventions.md:
        ``{"scale_px_per_m": float > 0, "rotation_rad": float, "translation_px": (x, y),
        "mirror": bool}``; None while not registered.
    landmarks_px : dict
        Clicked landmarks, name -> ``(x, y)`` pixels (OpenCV: x right, y down).
    landmark_weights : dict
        Optional per-landmark weights, name -> float >= 0 (names must be in ``landmarks_px``).
    hair_colour : dict or None
        ``{"shadow", "base", "highlight": (r, g, b) sRGB 0..1, "source": "photo" | "manual"}``.

    Notes
    -----
    The dicts are validated copies with tuples of floats; treat them as read-only and make a new
    block (``dataclasses.replace`` or :meth:`Project.with_photo`) to change them.
    """

    image: str
    registration: dict | None = None
    landmarks_px: dict = field(default_factory=dict)
    landmark_weights: dict = field(default_factory=dict)
    hair_colour: dict | None = None

    def __post_init__(self) -> None:
        problems: _Problems = []
        image = os.fspath(self.image) if isinstance(self.image, os.PathLike) else self.image
        img, reg, lm, w, hc = _check_photo_fields(
            image, self.registration, self.landmarks_px, self.landmark_weights,
            self.hair_colour, "PhotoBlock", problems)
        _raise_if(problems, ParameterError, "invalid PhotoBlock")
        for name, v in zip(("image", "registration", "landmarks_px", "landmark_weights",
                            "hair_colour"), (img, reg, lm, w, hc)):
            object.__setattr__(self, name, v)


def _check_project_strokes(strokes, path, problems) -> None:
    """Cross-stroke rules: at most one hairline and one volume stroke, unique ids, and the
    ``tie_id`` of a braid or strand stroke names a tie stroke of the project."""
    first_of: dict[str, int] = {}
    ids: dict[str, int] = {}
    ties: set = set()
    braids: list = []
    for i, s in enumerate(strokes):
        kind = s.kind if isinstance(s, Stroke) else s.get("kind") if isinstance(s, dict) else None
        sid = s.id if isinstance(s, Stroke) else s.get("id") if isinstance(s, dict) else None
        params = s.params if isinstance(s, Stroke) else s.get("params") if isinstance(
            s, dict) else None
        if kind == "tie" and isinstance(sid, str):
            ties.add(sid)
        if kind in ("braid", "strand") and isinstance(params, Mapping) and isinstance(
                params.get("tie_id"), str):
            braids.append((i, kind, params["tie_id"]))
        if kind in _SINGLE_KINDS:
            if kind in first_of:
                problems.append((f"{path}[{i}].kind",
                                 f"a second \"{kind}\" stroke (the first is {path}"
                                 f"[{first_of[kind]}]); a project holds at most one"))
            else:
                first_of[kind] = i
        if isinstance(sid, str):
            if sid in ids:
                problems.append((f"{path}[{i}].id", f"duplicate stroke id \"{sid}\" (also "
                                                    f"{path}[{ids[sid]}])"))
            else:
                ids[sid] = i
    for i, kind, tie_id in braids:
        if tie_id not in ties:
            problems.append((f"{path}[{i}].params.tie_id",
                             f"the {kind} starts from tie \"{tie_id}\", but the project has no "
                             f"tie stroke of that id; place the tie first, or give null to root "
                             f"the {kind} on the scalp"))


@dataclass(frozen=True)
class Project:
    """What the user drew and chose; loaded and saved by :mod:`photohair.io`.

    Parameters
    ----------
    head_mesh : str
        Path of the head mesh (absolute once loaded; written relative to the project file).
    strokes : tuple of Stroke
        In drawing order; at most one hairline and one volume stroke; ids unique; a braid's
        or strand's ``tie_id`` names a tie of the project.
    face_sphere : FaceSphere or None
        The push-back sphere in front of the face, or None.
    settings : Settings
        Build settings.
    photo : PhotoBlock or None
        The photo block of a photo project, or None for a plain sketch.
    body : BodyPose or None
        The user's turn, move and scale of the body under the head (photohair.head.body), or
        None for the body as the head puts it (the file then has no ``"body"`` block).

    Raises
    ------
    StrokeError
        Two hairline (or volume) strokes, duplicate ids, a braid from a missing tie, or a
        non-Stroke in ``strokes``.
    """

    head_mesh: str
    strokes: tuple = ()
    face_sphere: FaceSphere | None = None
    settings: Settings = field(default_factory=Settings)
    photo: PhotoBlock | None = None
    body: BodyPose | None = None

    def __post_init__(self) -> None:
        if isinstance(self.head_mesh, os.PathLike):
            object.__setattr__(self, "head_mesh", os.fspath(self.head_mesh))
        if not isinstance(self.head_mesh, str) or not self.head_mesh:
            raise ParameterError(f"Project.head_mesh must be a non-empty path string, got "
                                 f"{self.head_mesh!r}")
        strokes = tuple(self.strokes)
        for i, s in enumerate(strokes):
            if not isinstance(s, Stroke):
                raise StrokeError(f"Project.strokes[{i}] must be a Stroke, got "
                                  f"{type(s).__name__}")
        if not isinstance(self.settings, Settings):
            raise ParameterError(f"Project.settings must be a Settings, got "
                                 f"{type(self.settings).__name__}")
        if self.face_sphere is not None and not isinstance(self.face_sphere, FaceSphere):
            raise ParameterError("Project.face_sphere must be a FaceSphere or None")
        if self.photo is not None and not isinstance(self.photo, PhotoBlock):
            raise ParameterError("Project.photo must be a PhotoBlock or None")
        if self.body is not None and not isinstance(self.body, BodyPose):
            raise ParameterError("Project.body must be a BodyPose or None")
        problems: _Problems = []
        _check_project_strokes(strokes, "Project.strokes", problems)
        _raise_if(problems, StrokeError, "invalid Project")
        object.__setattr__(self, "strokes", strokes)

    # --- accessors ------------------------------------------------------------------------
    def _of_kind(self, kind: str) -> tuple:
        return tuple(s for s in self.strokes if s.kind == kind)

    @property
    def hairline(self) -> Stroke | None:
        """The hairline stroke (Section 3.2), or None."""
        found = self._of_kind("hairline")
        return found[0] if found else None

    @property
    def volume(self) -> Stroke | None:
        """The volume stroke (Section 3.5), or None."""
        found = self._of_kind("volume")
        return found[0] if found else None

    @property
    def strand_strokes(self) -> tuple:
        """The example strand strokes (Section 3.4), in drawing order."""
        return self._of_kind("strand")

    @property
    def cut_strokes(self) -> tuple:
        """The cut strokes (Section 3.5), in drawing order."""
        return self._of_kind("cut")

    @property
    def partings(self) -> tuple:
        """The parting strokes (issue 16), in drawing order."""
        return self._of_kind("parting")

    @property
    def direction_strokes(self) -> tuple:
        """The root-direction strokes (issue 16), in drawing order."""
        return self._of_kind("direction")

    @property
    def ties(self) -> tuple:
        """The ponytail ties (issue 16), in drawing order."""
        return self._of_kind("tie")

    @property
    def braids(self) -> tuple:
        """The braid strokes (issue 16), in drawing order."""
        return self._of_kind("braid")

    def stroke(self, stroke_id: str) -> Stroke:
        """The stroke with this id; StrokeError if there is none."""
        for s in self.strokes:
            if s.id == stroke_id:
                return s
        raise StrokeError(f"no stroke with id \"{stroke_id}\" in the project")

    # --- pure edits -----------------------------------------------------------------------
    def with_stroke(self, stroke: Stroke) -> "Project":
        """A copy with ``stroke`` appended.

        A hairline or volume stroke replaces the existing one of its kind (a project holds at
        most one; redrawing it is how the user changes it, paper Section 3.2).  A stroke whose id
        is already in the project is an error (use :meth:`replace_stroke`).
        """
        if not isinstance(stroke, Stroke):
            raise StrokeError(f"with_stroke expects a Stroke, got {type(stroke).__name__}")
        if any(s.id == stroke.id for s in self.strokes):
            raise StrokeError(f"a stroke with id \"{stroke.id}\" is already in the project; "
                              f"use replace_stroke to change it")
        kept = self.strokes
        if stroke.kind in _SINGLE_KINDS:
            kept = tuple(s for s in kept if s.kind != stroke.kind)
        return dataclasses.replace(self, strokes=kept + (stroke,))

    def without_stroke(self, stroke_id: str) -> "Project":
        """A copy without the stroke of this id; StrokeError if there is none."""
        self.stroke(stroke_id)
        return dataclasses.replace(self, strokes=tuple(s for s in self.strokes
                                                       if s.id != stroke_id))

    def replace_stroke(self, stroke_id: str, stroke: Stroke) -> "Project":
        """A copy with the stroke of this id replaced by ``stroke`` (same place in the order)."""
        self.stroke(stroke_id)
        if not isinstance(stroke, Stroke):
            raise StrokeError(f"replace_stroke expects a Stroke, got {type(stroke).__name__}")
        return dataclasses.replace(self, strokes=tuple(stroke if s.id == stroke_id else s
                                                       for s in self.strokes))

    def with_settings(self, **changes: Any) -> "Project":
        """A copy with some settings changed, e.g. ``with_settings(guides=300, seed=2)``."""
        names = {f.name for f in dataclasses.fields(Settings)}
        unknown = sorted(set(changes) - names)
        if unknown:
            raise ParameterError(f"unknown setting(s) {', '.join(unknown)}; known: "
                                 f"{', '.join(sorted(names))}")
        return dataclasses.replace(self, settings=dataclasses.replace(self.settings, **changes))

    def with_photo(self, photo: PhotoBlock | None = None, **changes: Any) -> "Project":
        """A copy with a new photo block.

        ``with_photo(PhotoBlock(...))`` sets it, ``with_photo(None)`` removes it, and keyword
        changes edit fields of the current block (``with_photo(registration={...})``), or of
        ``photo`` when both are given.
        """
        if photo is not None and not isinstance(photo, PhotoBlock):
            raise ParameterError(f"with_photo expects a PhotoBlock or None, got "
                                 f"{type(photo).__name__}")
        if changes:
            base = photo if photo is not None else self.photo
            if base is None:
                if "image" not in changes:
                    raise ParameterError("the project has no photo block; give image=... to "
                                         "create one")
                photo = PhotoBlock(**changes)
            else:
                photo = dataclasses.replace(base, **changes)
        return dataclasses.replace(self, photo=photo)

    def with_face_sphere(self, face_sphere: FaceSphere | None) -> "Project":
        """A copy with this push-back sphere (None removes it)."""
        return dataclasses.replace(self, face_sphere=face_sphere)

    def with_body(self, body: BodyPose | None) -> "Project":
        """A copy with this body pose (None: the body as the head puts it)."""
        return dataclasses.replace(self, body=body)

    def with_head_mesh(self, head_mesh: str | os.PathLike) -> "Project":
        """A copy pointing at another head mesh (e.g. after the user located a moved file)."""
        return dataclasses.replace(self, head_mesh=os.fspath(head_mesh))

