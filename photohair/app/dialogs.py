"""The app's dialogs and prompts: file dialogs, the help overlay, recovery, close and conflict.

Built once by :func:`photohair.app.ui.build_ui` (declarative Dear PyGui calls, one controller
call per button); shown and hidden from the state each frame (:meth:`AppUI._update_panels`).
"""

from __future__ import annotations

__all__ = ["SHORTCUTS", "add_file_dialogs", "add_prompts"]

#: What the help overlay lists (key, what it does).
SHORTCUTS = (
    ("H", "hairline mode: one stroke around the scalp, forehead to nape (redraw to change)"),
    ("S", "strand mode: draw example strands from the root down; click a root to select it"),
    ("double-click", "on an example's root (strand mode): delete it"),
    ("V", "volume mode: the outline of the whole hairdo"),
    ("C", "cut mode: a line where the hair is cut"),
    ("F", "face sphere: press at its centre, release at its radius"),
    ("R", "parting mode: draw a parting on the scalp (side or top view); click it to select"),
    ("D", "direction mode: draw the way hair leaves the scalp (side or top view)"),
    ("T", "tie mode: a ponytail's tie, press at its centre, release at its radius; strands "
          "drawn from it are its tail"),
    ("B", "braid mode: draw a braid root first, from a tie (or the scalp)"),
    ("Top view tab", "the head seen from above (face at the bottom): partings, directions, ties"),
    ("L", "landmarks: click the nose tip, chin, ... on the photo (N: next landmark)"),
    ("P", "photo alignment: drag = move, wheel = scale about the cursor, Q/E = rotate, M = mirror"),
    ("Shift + draw", "draw without snapping to the photo"),
    ("Alt + click", "eyedropper: take the hair colour from the photo there"),
    ("U", "update the whole head of hair (runs in the background)"),
    ("Delete", "delete the selected example, parting or direction stroke"),
    ("Ctrl+Z / Ctrl+Y", "undo / redo (Ctrl+Shift+Z also redoes)"),
    ("Ctrl+S", "save"),
    ("wheel / right drag", "on the canvas: zoom about the cursor / pan"),
    ("drag / wheel / right drag", "on the result view: orbit / zoom / pan"),
    ("F1 or ?", "show or hide this help"),
)


def add_file_dialogs(ui) -> None:
    """The file dialogs (open, save as, photo, export, report folder), hidden until asked for."""
    import dearpygui.dearpygui as dpg
    c, ids = ui.c, ui.ids

    def file_dialog(tag: str, label: str, exts, callback, default: str = ""):
        with dpg.file_dialog(label=label, directory_selector=False, show=False, modal=True,
                             width=700, height=420, callback=lambda s, a: callback(
                                 a["file_path_name"]), default_filename=default) as d:
            for e in exts:
                dpg.add_file_extension(e)
        ids[tag] = d

    def save_then(path):
        c.save_as(path)
        if ui.pending_save_then_close and not c.state.dirty:
            ui.quit_requested = True
        ui.pending_save_then_close = False

    file_dialog("dlg_open", "Open project", [".json", ".*"], lambda p: c.open(p))
    file_dialog("dlg_save", "Save project as", [".json"], save_then, "hair.project")
    file_dialog("dlg_photo", "Open photo", [".jpg", ".jpeg", ".png", ".*"],
                lambda p: c.open_photo(p))
    file_dialog("dlg_export", "Export hair (.usdc, .usda, .hair, .ply, .obj)",
                [".usdc", ".usda", ".hair", ".ply", ".obj", ".*"], lambda p: c.export(p), "hair")
    with dpg.file_dialog(label="Report folder", directory_selector=True, show=False, modal=True,
                         width=700, height=420,
                         callback=lambda s, a: c.make_report(a["file_path_name"])) as d:
        ids["dlg_report"] = d


def add_prompts(ui) -> None:
    """The help overlay and the modal prompts (recover, unsaved changes, changed on disk)."""
    import dearpygui.dearpygui as dpg
    c, ids = ui.c, ui.ids

    with dpg.window(label="Shortcuts", show=False, modal=False, width=760, height=690,
                    pos=(200, 90), no_collapse=True,
                    on_close=lambda *_: setattr(ui, "help_shown", False)) as ids["help"]:
        dpg.add_text("photohair: sketch a few strands over the side view, get a whole head of "
                     "hair (Wither et al. 2007)", wrap=720)
        dpg.add_separator()
        with dpg.table(header_row=False, borders_innerH=True):
            dpg.add_table_column(width_fixed=True, init_width_or_weight=190)
            dpg.add_table_column()
            for k, what in SHORTCUTS:
                with dpg.table_row():
                    dpg.add_text(k, color=(120, 220, 255))
                    dpg.add_text(what, wrap=520)

    with dpg.window(label="Recover unsaved work?", show=False, modal=True, no_close=True,
                    width=560, height=120, pos=(420, 260)) as ids["recovery"]:
        ids["recovery_text"] = dpg.add_text("", wrap=540)
        with dpg.group(horizontal=True):
            dpg.add_button(label="Recover", callback=lambda *_: c.recover())
            dpg.add_button(label="Open the saved file", callback=lambda *_: c.decline_recovery())

    def close_choice(choice):
        if choice == "save" and c.state.project_path is None:
            ui.pending_save_then_close = True
            c.state.close_requested = False
            dpg.configure_item(ids["dlg_save"], show=True)
            return
        if c.resolve_close(choice):
            ui.quit_requested = True

    with dpg.window(label="Unsaved changes", show=False, modal=True, no_close=True, width=460,
                    height=120, pos=(500, 300)) as ids["close_prompt"]:
        dpg.add_text("The project has unsaved changes. Save them before quitting?")
        with dpg.group(horizontal=True):
            dpg.add_button(label="Save", callback=lambda *_: close_choice("save"))
            dpg.add_button(label="Discard", callback=lambda *_: close_choice("discard"))
            dpg.add_button(label="Cancel", callback=lambda *_: close_choice("cancel"))

    def conflict_choice(choice):
        if choice == "save_as":
            c.state.save_conflict = None
            dpg.configure_item(ids["dlg_save"], show=True)
            return
        c.resolve_save_conflict(choice)

    with dpg.window(label="The file changed on disk", show=False, modal=True, no_close=True,
                    width=520, height=130, pos=(480, 300)) as ids["conflict_prompt"]:
        dpg.add_text("The project file was changed by another program since you opened it. "
                     "Overwrite those changes with yours, or save yours under another name?",
                     wrap=500)
        with dpg.group(horizontal=True):
            dpg.add_button(label="Overwrite", callback=lambda *_: conflict_choice("overwrite"))
            dpg.add_button(label="Save As...", callback=lambda *_: conflict_choice("save_as"))
            dpg.add_button(label="Cancel", callback=lambda *_: conflict_choice("cancel"))
