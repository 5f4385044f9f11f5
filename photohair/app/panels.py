"""The app's panels: mode, progress, status, errors, prompts shown, and the parameter panel.

:func:`add_selected_panel` makes the parameter panel (the window's right-hand column, inside
:func:`~photohair.app.ui.build_ui`): the sliders of an example strand and of each stroke kind's
parameters, each slider as wide as the column leaves once the longest label fits beside it, and
the hair colour.  :class:`Panels` is a part of :class:`~photohair.app.ui.AppUI`: once a frame
it puts the state into the window's items (the title, the mode, the progress bar, the status
line, the errors, which prompt shows) and, when the selection changes, fills the parameter
panel: what was inferred from the selected example strand (with its override sliders), or the
parameters of the selected parting or direction stroke (issue 16) with their sliders, and for a
selected tie its radius and its tail's width (a tie's ``tail_width_m``, scaled as a whole).
"""

from __future__ import annotations

import json

import numpy as np

from photohair.app.state import MODE_KEYS, OVERRIDABLE_PARAMS, STROKE_PARAM_SLIDERS, Mode

__all__ = ["Panels", "add_selected_panel"]


def _mode_label(mode: Mode) -> str:
    return f"{mode.value.replace('_', ' ')} ({MODE_KEYS[mode]})"


#: Stroke parameters shown in other units on their sliders: name -> factor (cm, mm).
_STROKE_SLIDER_SCALE = {"falloff_m": 100.0, "gap_m": 1000.0, "radius_m": 100.0,
                        "period_m": 100.0, "width_m": 100.0}


def _to_slider(name: str, value: float) -> float:
    if name == "length_m":
        return 100.0 * value
    if name == "young_modulus_pa":
        return value / 1e9
    return value


def _from_slider(name: str, value: float) -> float:
    if name == "length_m":
        return value / 100.0
    if name == "young_modulus_pa":
        return value * 1e9
    return value


#: The example strand's sliders: name -> (label, factor to the slider's unit, format).
_PARAM_SLIDERS = {"length_m": ("length (cm)", 100, "%.1f"),
                  "curvature_per_m": ("curvature (1/m)", 1, "%.1f"),
                  "ellipticity": ("ellipticity", 1, "%.3f"),
                  "young_modulus_pa": ("stiffness (GPa)", 1e-9, "%.2f")}
#: Width (px) of one character of Dear PyGui's default font (ProggyClean 13, monospaced), and
#: the gap between a slider and its label.
GLYPH_PX = 7
LABEL_GAP_PX = 12


def slider_labels() -> list[str]:
    """Every label of the parameter panel's sliders."""
    return ([label for label, _, _ in _PARAM_SLIDERS.values()]
            + [label for sliders in STROKE_PARAM_SLIDERS.values()
               for label, _, _ in sliders.values()])


def add_selected_panel(c, ids: dict) -> None:
    """The parameter panel's items, in the current container (the right-hand column); their
    ids go into ``ids``.  A slider's ``width`` is negative: the column's width less its longest
    label, so that no label is clipped at the column's edge, whatever the window's width."""
    import dearpygui.dearpygui as dpg

    width = -(GLYPH_PX * max(len(t) for t in slider_labels()) + LABEL_GAP_PX)
    dpg.add_text("Selected", color=(120, 220, 255))
    ids["params_text"] = dpg.add_text("", wrap=0)  # wrapped at the column's edge
    with dpg.group() as ids["params_group"]:
        ids["sliders"] = {}
        for name, (lo, hi) in OVERRIDABLE_PARAMS.items():
            label, k, fmt = _PARAM_SLIDERS[name]
            ids["sliders"][name] = dpg.add_slider_float(
                label=label, min_value=lo * k, max_value=hi * k, format=fmt, width=width,
                user_data=name, callback=lambda s, a, u: c.set_override(u, _from_slider(u, a)))
        dpg.add_button(label="Back to inferred values", callback=lambda *_: c.clear_overrides())
        dpg.add_button(label="Delete this example (Del)",
                       callback=lambda *_: c.delete_example(c.state.selected_id))
    with dpg.group(show=False) as ids["stroke_params_group"]:
        ids["stroke_sliders"] = {}
        for kind, sliders in STROKE_PARAM_SLIDERS.items():
            for name, (label, lo, hi) in sliders.items():
                k = _STROKE_SLIDER_SCALE.get(name, 1.0)
                ids["stroke_sliders"][(kind, name)] = dpg.add_slider_float(
                    label=label, min_value=lo * k, max_value=hi * k, width=width,
                    format="%.1f", user_data=name, show=False,
                    callback=lambda s, a, u: c.set_stroke_param(
                        u, a / _STROKE_SLIDER_SCALE.get(u, 1.0)))
        with dpg.group(show=False) as ids["tail_width_group"]:  # a tie: its tail's width
            ids["tail_width"] = dpg.add_slider_float(
                label="tail width (cm)", min_value=0.2, max_value=30.0, width=width,
                format="%.1f", callback=lambda s, a, u: c.set_tail_width(a / 100.0))
            dpg.add_button(label="Tail width from the strokes",
                           callback=lambda *_: c.set_tail_width(None))
        dpg.add_button(label="Delete this stroke (Del)",
                       callback=lambda *_: c.delete_example(c.state.selected_id))
    dpg.add_separator()
    dpg.add_text("Hair colour", color=(120, 220, 255))
    ids["colour"] = dpg.add_color_edit(
        default_value=[int(255 * x) for x in c.hair_colour()] + [255], no_alpha=True,
        width=180, callback=lambda s, a: c.set_colour(_colour01(a)))
    dpg.add_button(label="From the photo", callback=lambda *_: c.colour_from_photo())


def _colour01(value) -> tuple:
    v = np.asarray(value, dtype=float).reshape(-1)[:3]
    if v.max() > 1.0:
        v = v / 255.0
    return tuple(float(x) for x in np.clip(v, 0, 1))


class Panels:
    """Fills the window's panels from the state (a part of the AppUI)."""

    # --- panels -----------------------------------------------------------------------------
    def _update_panels(self) -> None:
        import dearpygui.dearpygui as dpg
        st = self.c.state
        dpg.set_viewport_title(st.title)
        dpg.set_value(self.ids["mode"], _mode_label(st.mode))
        if st.progress is not None:
            stage, f = st.progress
            dpg.set_value(self.ids["progress"], f)
            dpg.configure_item(self.ids["progress"], overlay=f"{stage} {100 * f:.0f}%")
        else:
            done = st.hairstyle_current
            dpg.set_value(self.ids["progress"], 1.0 if done else 0.0)
            dpg.configure_item(self.ids["progress"],
                               overlay="whole head up to date" if done else
                               ("whole head out of date: press U" if st.hairstyle else "press U"))
        fps = 1.0 / np.median(self.frame_times[-30:]) if self.frame_times else 0.0
        examples = f"{len(st.examples)}/{len(st.project.strand_strokes)} examples solved"
        dpg.set_value(self.ids["status"], f"{st.status}   |   {examples}   |   {fps:.0f} fps")
        errs = st.errors[-3:]
        dpg.set_value(self.ids["errors"], "\n".join(f"{e.action}: {e.message}" for e in errs))
        dpg.configure_item(self.ids["errors_group"], show=bool(errs))
        dpg.configure_item(self.ids["photo_controls"], show=st.photo is not None)
        reg = st.registration
        if reg is not None and not dpg.is_item_active(self.ids["yaw"]):  # landmarks may have fitted it
            dpg.set_value(self.ids["yaw"], float(np.degrees(reg.yaw_rad)))
        dpg.configure_item(self.ids["undo"], enabled=self.c.can_undo)
        dpg.configure_item(self.ids["redo"], enabled=self.c.can_redo)
        dpg.configure_item(self.ids["recovery"], show=st.recovery_path is not None)
        if st.recovery_path:
            dpg.set_value(self.ids["recovery_text"],
                          f"An autosave newer than the project was found:\n{st.recovery_path}\n"
                          f"Recover it (your unsaved work from last time)?")
        dpg.configure_item(self.ids["close_prompt"], show=st.close_requested)
        dpg.configure_item(self.ids["conflict_prompt"], show=st.save_conflict is not None)
        key = (st.selected_id, st.selected_id in st.examples and id(st.examples[st.selected_id]),
               json.dumps(st.overrides.get(st.selected_id or "", {})), st.revision)
        if key != self.panel_key:
            self.panel_key = key
            self._update_param_panel()

    def _update_stroke_panel(self, stroke) -> None:
        """The sliders of a selected parting or direction stroke."""
        import dearpygui.dearpygui as dpg
        shown = stroke is not None and stroke.kind in STROKE_PARAM_SLIDERS
        dpg.configure_item(self.ids["stroke_params_group"], show=shown)
        for (kind, name), item in self.ids["stroke_sliders"].items():
            on = shown and kind == stroke.kind
            dpg.configure_item(item, show=on)
            if on:
                dpg.set_value(item, float(stroke.params[name]) * _STROKE_SLIDER_SCALE.get(name, 1.0))
        tail = self.c.tail_width_m(stroke.id) if shown and stroke.kind == "tie" else None
        dpg.configure_item(self.ids["tail_width_group"], show=tail is not None)
        if tail is not None:
            dpg.set_value(self.ids["tail_width"], 100.0 * tail)
        if shown:
            dpg.set_value(self.ids["params_text"],
                          f"{stroke.kind} stroke on the {stroke.view} view ({len(stroke.points)} "
                          f"points); drag a slider to change it (undo: Ctrl+Z)")

    def _update_param_panel(self) -> None:
        import dearpygui.dearpygui as dpg
        st = self.c.state
        stroke = self.c._stroke_or_none(st.selected_id) if st.selected_id else None
        self._update_stroke_panel(stroke)
        ex = st.examples.get(st.selected_id) if st.selected_id else None
        dpg.configure_item(self.ids["params_group"], show=ex is not None)
        if stroke is not None and stroke.kind in STROKE_PARAM_SLIDERS:
            return
        if ex is None:
            dpg.set_value(self.ids["params_text"],
                          "Select an example strand (click its root in mode S)\n"
                          "to see and change what was inferred from it.")
            return
        rep = ex.report or {}
        inf = ex.inferred
        lines = [f"inferred length      {100 * inf.length_m:.1f} cm",
                 f"natural curvature    {inf.curvature_per_m:.1f} 1/m",
                 f"ellipticity          {inf.ellipticity:.3f}",
                 f"stiffness (Young)    {inf.young_modulus_pa / 1e9:.2f} GPa",
                 f"fit used             {rep.get('fit_method', '?')}"
                 f" ({rep.get('curvature_source', '?')})",
                 f"straight             {rep.get('straight', '?')}",
                 f"solve time           {1000 * ex.solve_s:.0f} ms"]
        if rep.get("strand_model") == "shape":  # how far natural hair follows the drawing
            lines += [f"shape error          {100 * rep.get('shape_error', 0.0):.2f} % of L",
                      f"stiffness needed     x{rep.get('stiffness_factor', 1.0):.1f} natural",
                      f"const-kappa0 resid.  {rep.get('parametric_residual', 0.0):.2f}"
                      f" (0: natural hair holds it)"]
        dpg.set_value(self.ids["params_text"], "\n".join(lines))
        for name, item in self.ids["sliders"].items():
            value = getattr(ex.params, name)
            dpg.set_value(item, _to_slider(name, value))
