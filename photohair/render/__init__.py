"""photohair.render: offscreen hair rendering with pyrender (issue 5).

Strands ``(S, n, 3)`` metres are shaded on the CPU (Kajiya-Kay diffuse, Marschner-style R / TRT
highlights, deep-opacity self-shadowing, density ambient occlusion) and drawn as one
camera-facing ribbon mesh through pyrender/EGL, from the side-view, an orbit or a registered
photo camera, giving RGBA, an exact hair mask and depth.  pyrender is imported lazily (only when
something is drawn), see :mod:`photohair.render.context`.  :mod:`photohair.render.views` renders
a built hairstyle from named views to PNG files (what ``photohair render`` writes).
"""

from .camera import OrbitCamera, RegisteredCamera, SideViewCamera
from .render import RenderResult, key_light_dir, render_hair
from .shading import HairColour, HairShading, shade_strands
from .worker import RenderWorker

__all__ = [
    "SideViewCamera",
    "OrbitCamera",
    "RegisteredCamera",
    "render_hair",
    "RenderResult",
    "key_light_dir",
    "RenderWorker",
    "shade_strands",
    "HairColour",
    "HairShading",
]
