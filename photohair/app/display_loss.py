"""Keep the last edits when the display goes away: autosave from Xlib's I/O error handler.

Xlib ends the process (``exit(1)``) when its connection to the X server breaks (the display
closed, its server killed, a remote session dropped), from inside Dear PyGui's frame (GLFW talks
to X through the process's libX11).  Python's own exit handlers do not run then, so the edits made
since the last autosave (it is due AUTOSAVE_DELAY_S after the last change) were lost.
:func:`on_display_loss` installs an I/O error handler in that libX11 which runs a callback (the
app's autosave) and then ends the process with status 1, as Xlib would have.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import sys

__all__ = ["on_display_loss"]

_HANDLER = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p)
_installed: list = []  # the ctypes callback must live as long as libX11 may call it


def on_display_loss(callback) -> bool:
    """Run ``callback()`` when the X connection breaks, then end the process (status 1).

    Returns False where there is no libX11 to hook (Windows, macOS, a Wayland-only desktop):
    there the window system's own way of ending the app applies."""
    name = ctypes.util.find_library("X11") or "libX11.so.6"
    try:
        x11 = ctypes.CDLL(name)
        setter = x11.XSetIOErrorHandler
    except (OSError, AttributeError):
        return False

    def handler(_display) -> int:
        try:
            saved = callback()
            print("photohair gui: the display went away"
                  + (": the last edits are in the autosave" if saved else ""),
                  file=sys.stderr, flush=True)
        except BaseException as exc:  # noqa: BLE001 - the process ends here either way
            print(f"photohair gui: the display went away and the autosave failed: {exc}",
                  file=sys.stderr, flush=True)
        os._exit(1)  # Xlib would exit if the handler returned; no Python cleanup over a dead X
        return 1

    hook = _HANDLER(handler)
    setter.restype = ctypes.c_void_p
    setter.argtypes = [_HANDLER]
    setter(hook)
    _installed.append(hook)
    return True
