"""Everything the desktop app knows, in one object (issue 7; paper Section 3.1).

The paper's interaction has two viewports and three steps (scalp, example strands and volume,
full head).  :class:`AppState` holds what they show and what the user did: the current
:class:`~photohair.io.Project` and its file, the dirty flag, the undo/redo stacks (snapshots of
``project_to_dict`` plus the app's parameter overrides), the mode, the selected example, the
cached scalp and example strands, the last full :class:`Hairstyle`, the photo and its
registration, progress and the errors to show.  It is plain data: no Dear PyGui, no threads;
:mod:`photohair.app.controller` changes it, :mod:`photohair.app.ui` draws it.
"""

from __future__ import annotations

import enum
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["Mode", "MODE_KEYS", "STROKE_MODES", "VIEW_MODES", "STROKE_PARAM_SLIDERS", "AppState", "ErrorEntry", "ExampleView", "HairstyleView", "Snapshot",
           "OVERRIDABLE_PARAMS", "MAX_UNDO"]

#: How many edits the undo stack keeps.
MAX_UNDO = 200

#: Example-strand parameters the sliders may override (StrandParams field -> slider range).
OVERRIDABLE_PARAMS = {
    "length_m": (0.01, 1.2),
    "curvature_per_m": (0.0, 400.0),
    "ellipticity": (0.0, 0.3),
    "young_modulus_pa": (0.5e9, 100e9),
}


class Mode(str, enum.Enum):
    """What a stroke or click on the side-view canvas does."""

    HAIRLINE = "hairline"      # Section 3.2: one stroke bounds the scalp (replaces the old one)
    STRAND = "strand"          # Sections 2, 3.4: an example strand, root first
    VOLUME = "volume"          # Section 3.5: the silhouette of the hair volume
    CUT = "cut"                # Section 3.5: a cut line
    LANDMARKS = "landmarks"    # Section 4 / issue 6: click head landmarks on the photo
    PHOTO = "photo"            # align the photo by hand: drag, wheel, rotate, mirror
    FACE_SPHERE = "face_sphere"  # Section 3.5: press at the centre, release at the radius
    PARTING = "parting"        # issue 16: a parting on the scalp (side or top view)
    DIRECTION = "direction"    # issue 16: the direction hair leaves the scalp (side or top view)
    TIE = "tie"                # issue 16: a ponytail's tie: press at its centre, release at its radius
    BRAID = "braid"            # issue 16: a braid's centre line, from a tie or the scalp


#: Keyboard shortcut of each mode (the UI shows them on the buttons and in the help overlay).
MODE_KEYS = {Mode.HAIRLINE: "H", Mode.STRAND: "S", Mode.VOLUME: "V", Mode.CUT: "C",
             Mode.LANDMARKS: "L", Mode.PHOTO: "P", Mode.FACE_SPHERE: "F", Mode.PARTING: "R",
             Mode.DIRECTION: "D", Mode.TIE: "T", Mode.BRAID: "B"}

#: The modes in which a stroke becomes a project stroke of the same kind.
STROKE_MODES = (Mode.HAIRLINE, Mode.STRAND, Mode.VOLUME, Mode.CUT, Mode.PARTING,
                Mode.DIRECTION, Mode.BRAID)

#: The modes each sketch view accepts (the top view: the kinds drawn over the whole scalp).
VIEW_MODES = {"side": tuple(Mode), "top": (Mode.PARTING, Mode.DIRECTION, Mode.TIE)}

#: The stroke parameters the panel edits, per kind: name -> (label, low, high, step).
STROKE_PARAM_SLIDERS = {
    "parting": {"angle_deg": ("tilt away (deg)", 0.0, 90.0),
                "falloff_m": ("reach (cm)", 0.005, 0.1),
                "gap_m": ("bare line half-width (mm)", 0.0, 0.006)},
    "direction": {"tilt_deg": ("tilt from the scalp (deg)", 0.0, 89.0)},
    "tie": {"radius_m": ("tie radius (cm)", 0.003, 0.1)},
    "braid": {"period_m": ("plait period (cm)", 0.01, 0.5),
              "width_m": ("braid width (cm)", 0.005, 0.2)},
}


@dataclass(frozen=True)
class Snapshot:
    """One undo step: the project as a dict (``project_to_dict``) and the parameter overrides."""

    project: dict
    overrides: dict
    label: str = ""


@dataclass(frozen=True)
class ErrorEntry:
    """An error to show in the window (time.time() stamp, what was being done, the message)."""

    time_s: float
    action: str
    message: str


@dataclass(frozen=True)
class ExampleView:
    """The solved strand of one example stroke, as the result view and the parameter panel use it.

    Attributes
    ----------
    stroke_id : str
    key : tuple
        What it was solved from (stroke points, scalp, overrides); a result whose key is not the
        wanted one any more is stale and dropped.
    points_m : (n, 3) float64
        The strand in world metres, root first.
    params : StrandParams
        The parameters used (inferred, then the overrides applied).
    inferred : StrandParams
        The parameters the sketch inference found (before overrides).
    report : dict
        What the inference measured (``SketchReport.to_dict()``, or the example's own report).
    solve_s : float
        Seconds from submitting the solve to its result.
    """

    stroke_id: str
    key: tuple
    points_m: np.ndarray
    params: Any
    inferred: Any
    report: dict
    solve_s: float = 0.0


@dataclass
class AppState:
    """The whole state of the app (mutable; changed only through the controller).

    Attributes
    ----------
    project : Project
        What the user drew and chose.
    project_path : str or None
        The file it was opened from / saved to; None while untitled.
    dirty : bool
        Changed since it was last saved or opened.
    revision : int
        Incremented by every change of the project or overrides (stale-result test).
    undo_stack, redo_stack : list of Snapshot
    mode : Mode
    selected_id : str or None
        The selected stroke: an example strand (its inferred parameters are shown) or a parting
        or direction stroke (its own parameters are shown).
    overrides : dict
        stroke id -> {StrandParams field: value}: slider values replacing the inferred ones.
    scalp : Scalp or None
        The scalp of the current hairline (None until computed or without a hairline).
    scalp_key : tuple or None
        What ``scalp`` was computed from.
    examples : dict
        stroke id -> :class:`ExampleView`, the live-preview strands.
    hairstyle : Hairstyle or None
        The last full update; ``hairstyle_revision`` is the revision it was built from.
    photo : Photo or None
        The loaded photograph of ``project.photo``.
    landmark_name : str
        The head landmark the next click in landmark mode places.
    progress : tuple (stage, fraction) or None
        Progress of the running full update.
    errors : list of ErrorEntry
        Newest last; the UI shows the last few.
    status : str
        One line for the status bar.
    last_change_s : float
        time.monotonic() of the last edit (autosave waits for a quiet moment).
    autosaved_revision : int
        The revision last written to the autosave file (-1: none).
    recovery_path : str or None
        An autosave newer than the project file, offered to the user on start.
    close_requested : bool
        The user asked to quit with unsaved changes: the UI shows the save/discard prompt.
    file_fingerprint : tuple or None
        ``(mtime_ns, size, sha256)`` of the project file when it was opened or last saved.
    save_conflict : str or None
        A save found the file changed on disk since then: the UI asks (overwrite, Save As,
        cancel) before anything is written.
    """

    project: Any
    project_path: str | None = None
    dirty: bool = False
    revision: int = 0
    undo_stack: list = field(default_factory=list)
    redo_stack: list = field(default_factory=list)
    mode: Mode = Mode.HAIRLINE
    selected_id: str | None = None
    overrides: dict = field(default_factory=dict)
    scalp: Any = None
    scalp_key: tuple | None = None
    examples: dict = field(default_factory=dict)
    hairstyle: Any = None
    hairstyle_revision: int = -1
    photo: Any = None
    landmark_name: str = "nose_tip"
    progress: tuple | None = None
    errors: list = field(default_factory=list)
    status: str = ""
    last_change_s: float = field(default_factory=time.monotonic)
    autosaved_revision: int = -1
    recovery_path: str | None = None
    close_requested: bool = False
    file_fingerprint: tuple | None = None
    save_conflict: str | None = None

    @property
    def registration(self):
        """The photo's :class:`~photohair.photo.Registration`, or None."""
        from photohair.photo import Registration
        block = self.project.photo
        if block is None or block.registration is None:
            return None
        return Registration.from_dict(block.registration)

    @property
    def hairstyle_current(self) -> bool:
        """Whether the last full update was built from the project as it is now."""
        return self.hairstyle is not None and self.hairstyle_revision == self.revision

    @property
    def title(self) -> str:
        """Window title: file name, a star when there are unsaved changes."""
        name = self.project_path.rsplit("/", 1)[-1] if self.project_path else "untitled"
        return f"photohair - {name}{' *' if self.dirty else ''}"

    def example_strands(self) -> list:
        """The live-preview strands of the current strand strokes, in drawing order."""
        out = []
        for s in self.project.strand_strokes:
            ex = self.examples.get(s.id)
            if ex is not None:
                out.append(ex.points_m)
        return out


@dataclass(frozen=True)
class HairstyleView:
    """What the app keeps of a full update (a Hairstyle without its head, scalp and roots).

    Built in the worker process so that only arrays cross the process boundary.

    Attributes
    ----------
    guides_m : (G, m, 3) float64
    strands_m : (N, m, 3) float64
    strand_widths_m : (N,) float64 or float
    colour : tuple of 3 floats (sRGB base)
    timings : dict
    summary : dict
        ``Hairstyle.summary()`` when the library provides it.
    """

    guides_m: np.ndarray
    strands_m: np.ndarray
    strand_widths_m: Any
    colour: tuple
    timings: dict
    summary: dict
