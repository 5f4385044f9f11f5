"""The app's photo tools (issue 12): "Propose from photo" and "Fit to photo".

Both act on the open project through the controller's own edits (one undo step each, the project
stays as it was on an error) and call the same library functions as ``photohair propose`` and
``photohair fit``.  The fit runs on a thread (the search polls ``cancel`` between evaluations);
:meth:`PhotoTools.poll`, called every frame, shows its progress and applies its result.
"""

from __future__ import annotations

import threading

from photohair.errors import PhotohairError, RegistrationError

__all__ = ["PhotoTools"]


class PhotoTools:
    """Propose / fit for one :class:`~photohair.app.controller.Controller`."""

    def __init__(self, controller):
        self.c = controller
        self._thread: threading.Thread | None = None
        self._cancel = threading.Event()
        self._result = None
        self._error: BaseException | None = None
        self._progress = ("", 0.0)
        self._revision = None
        # (the project propose ran on, the project it made): while the latter is still the open
        # project, the fit scores the user's own strokes as a second start
        self._proposed = None

    # --- helpers -------------------------------------------------------------------------
    def _ready(self) -> None:
        st = self.c.state
        if st.project.photo is None or st.registration is None:
            raise RegistrationError("open and register a photo first (File > Open photo, then P or L)")
        if not st.project.strand_strokes:
            raise PhotohairError("trace at least one strand stroke over the photo's hair first (mode S): "
                                 "it seeds the photo's hair mask")

    @property
    def fitting(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    # --- propose ---------------------------------------------------------------------------
    def propose(self) -> bool:
        """Add the strokes proposed from the photo (volume, cuts, hairline, face sphere)."""
        try:
            self._ready()
            from photohair.validate.photo_project import propose_project

            new, proposal = propose_project(self.c.state.project)
        except PhotohairError as exc:
            self.c.report_error("propose", self.c._message(exc))
            return False
        traced = self.c.state.project
        self.c.end_gesture()
        self.c._commit(new, label="proposed from photo")
        self._proposed = (traced, self.c.state.project)
        self.c.state.status = "proposed from the photo: " + "; ".join(proposal.notes)
        return True

    # --- fit -------------------------------------------------------------------------------
    def start_fit(self, budget_s: float = 60.0) -> bool:
        """Start fitting the open project to its photo on a thread (one at a time)."""
        if self.fitting:
            return False
        try:
            self._ready()
        except PhotohairError as exc:
            self.c.report_error("fit", str(exc))
            return False
        project = self.c.state.project
        traced = self._proposed[0] if self._proposed is not None and self._proposed[1] == project else None
        self._revision = self.c.state.revision
        self._cancel.clear()
        self._result = self._error = None
        self._progress = ("starting", 0.0)

        def work():
            from photohair.validate.fit import fit_project
            try:
                self._result = fit_project(project, budget_s=budget_s, cancel=self._cancel.is_set,
                                           progress=lambda f, msg: setattr(self, "_progress", (msg, f)),
                                           traced=traced)
            except BaseException as exc:  # shown by poll() on the GUI thread
                self._error = exc

        self._thread = threading.Thread(target=work, name="photohair-fit", daemon=True)
        self._thread.start()
        self.c.state.status = "fitting to the photo..."
        return True

    def cancel(self) -> None:
        """Stop the fit at the next evaluation (the best so far is applied)."""
        self._cancel.set()

    def wait(self, timeout_s: float | None = None) -> None:
        """Wait for a running fit (tests, scripts)."""
        if self._thread is not None:
            self._thread.join(timeout_s)

    def poll(self) -> bool:
        """Show the fit's progress; apply its result when it is done.  True if it changed the project."""
        st = self.c.state
        if self._thread is None:
            return False
        if self._thread.is_alive():
            msg, frac = self._progress
            st.progress = (f"fit: {msg}", frac)
            return False
        self._thread = None
        st.progress = None
        if self._error is not None:
            exc, self._error = self._error, None
            if isinstance(exc, PhotohairError):
                self.c.report_error("fit", self.c._message(exc))
            else:
                self.c.report_error("fit", f"{type(exc).__name__}: {exc}")
            return False
        res, self._result = self._result, None
        if st.revision != self._revision:
            self.c.report_error("fit", "the project changed while it was being fitted; fit it again")
            return False
        self.c.end_gesture()
        self.c._commit(res.project, label="fit to photo")
        b, a = res.before, res.after
        start = ", from your traced strokes (they scored better than the proposal)" if res.start == "traced" else ""
        st.status = (f"fit to photo ({res.stopped}, {res.evaluations} evaluations, {res.elapsed_s:.0f} s{start}): "
                     f"IoU {b['silhouette_iou']:.2f} -> {a['silhouette_iou']:.2f}, orientation "
                     f"{b['orientation_deg']:.0f} -> {a['orientation_deg']:.0f} deg (Ctrl+Z undoes it)")
        return True
