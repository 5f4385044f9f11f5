"""Every exception photohair raises on purpose, in one place.

All derive from :class:`PhotohairError`, so a caller (the CLI, the app) can catch the
package's own errors and show their message, which always says what was wrong with the input
and, where possible, how to fix it.  Errors about bad values also derive from ``ValueError``.
Add new types here (append only), never define exception classes elsewhere.
"""

from __future__ import annotations


class PhotohairError(Exception):
    """Base class of all photohair errors."""


class ParameterError(PhotohairError, ValueError):
    """A physical or numerical parameter is out of range, NaN or of the wrong shape.

    The message names the field, e.g. ``StrandParams.length_m must be > 0, got -0.1``.
    """


class ConvergenceError(PhotohairError, RuntimeError):
    """A solver did not converge and the caller asked for a hard failure."""


class StrokeError(PhotohairError, ValueError):
    """A drawn stroke cannot be used (too short, NaN, degenerate, outside the scalp ...)."""


class MeshError(PhotohairError, ValueError):
    """A head mesh cannot be loaded or used (no faces, NaN, not watertight, bad scale ...)."""


class ScalpError(PhotohairError, ValueError):
    """A hairline does not hit the head or does not enclose a region."""


class ProjectFileError(PhotohairError, ValueError):
    """A project file is malformed; the message lists each problem with its JSON path."""


class ExportError(PhotohairError, RuntimeError):
    """Writing or reading back an export (USD, .hair, PLY, OBJ) failed."""


class PhotoError(PhotohairError, ValueError):
    """A photograph cannot be loaded (corrupt, unsupported, too many pixels ...)."""


class RegistrationError(PhotohairError, ValueError):
    """Photo registration is impossible with the given landmarks or values."""


class RenderError(PhotohairError, RuntimeError):
    """Offscreen rendering failed (e.g. no EGL/OSMesa library); the message names the cause."""


class ReportError(PhotohairError, RuntimeError):
    """The validation report could not be produced."""


class OutputError(PhotohairError, ValueError):
    """An output folder or file (``-o``) cannot be used: an existing file, a read-only folder, a
    folder holding the user's own files, a device node as a save target ..."""


class OutputLockedError(OutputError):
    """Another photohair process is writing the same output folder now."""


class SaveConflictError(PhotohairError, RuntimeError):
    """The file changed on disk since it was opened; saving would overwrite those changes."""


class BatchError(PhotohairError, RuntimeError):
    """A batch cannot start: no project matches an input, an unknown kind, a Dask cluster that
    cannot be reached or whose workers do not see the inputs and outputs (shared file system)."""
