"""What every action of the app shares: errors go to the window, the project stays as it was.

:func:`guarded` wraps a :class:`~photohair.app.controller.Controller` method so that photohair's
errors (and unexpected ones) end in ``state.errors`` instead of the GUI's frame loop (the brief:
a failed step leaves the project as it was).
"""

from __future__ import annotations

import functools
import traceback

from photohair.errors import PhotohairError

__all__ = ["guarded"]


def guarded(action: str):
    """Decorator: errors of an action go into ``state.errors``; the project is left as it was."""
    def wrap(fn):
        @functools.wraps(fn)
        def inner(self, *args, **kwargs):
            try:
                return fn(self, *args, **kwargs)
            except PhotohairError as exc:
                self.report_error(action, self._message(exc))
            except (OSError, ValueError, TypeError, KeyError, RuntimeError) as exc:
                self.report_error(action, f"{type(exc).__name__}: {exc}")
                traceback.print_exc()
            return None
        return inner
    return wrap
