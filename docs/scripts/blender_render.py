"""Picture for docs/io.md: a built hair.usdc imported into Blender (bpy wheel) next to the head
mesh file, rendered with Workbench.  The hair material takes the mean of the imported
displayColor (Workbench shows no curve-domain colours); the head is skin-coloured.

Run: ``.venv-bpy/bin/python docs/scripts/blender_render.py HEAD.obj hair.usdc OUT.png BLENDER_WORKBENCH``
"""
import bpy, sys, math
from mathutils import Vector
head, hair, out, engine = sys.argv[1:5]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.wm.obj_import(filepath=head)
h = bpy.context.selected_objects[0]
bpy.ops.wm.usd_import(filepath=hair)
scene = bpy.context.scene
scene.render.engine = engine
scene.render.resolution_x = scene.render.resolution_y = 640
if engine == "CYCLES":
    scene.cycles.samples = 16
    scene.cycles.device = "CPU"
cam_data = bpy.data.cameras.new("cam"); cam = bpy.data.objects.new("cam", cam_data)
scene.collection.objects.link(cam); scene.camera = cam
# head centre in world
import numpy as np
pts = np.array([h.matrix_world @ v.co for v in h.data.vertices])
c = Vector(((pts.min(0) + pts.max(0)) / 2).tolist())
cam.location = c + Vector((-0.55, -0.45, 0.12))
d = c - cam.location
cam.rotation_euler = d.to_track_quat('-Z', 'Y').to_euler()
cam_data.lens = 50
light = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN")); scene.collection.objects.link(light)
light.rotation_euler = (math.radians(50), math.radians(10), math.radians(-40))
world = bpy.data.worlds.new("w"); scene.world = world
for o in bpy.data.objects:
    if o.type == "CURVES":
        mat = bpy.data.materials.new("hair"); mat.use_nodes = True
        nt = mat.node_tree; bsdf = nt.nodes.get("Principled BSDF")
        attr = nt.nodes.new("ShaderNodeAttribute"); attr.attribute_name = "displayColor"
        nt.links.new(attr.outputs["Color"], bsdf.inputs["Base Color"])
        o.data.materials.append(mat)
scene.display.shading.light = "STUDIO"
scene.display.shading.color_type = "MATERIAL"
for o in bpy.data.objects:
    if o.type == "CURVES" and "displayColor" in o.data.attributes:
        src = o.data.attributes["displayColor"]
        cc = np.zeros(len(src.data) * 4); src.data.foreach_get("color", cc); cc = cc.reshape(-1, 4)
        m = cc.mean(0); o.data.materials[0].diffuse_color = (m[0], m[1], m[2], 1.0)
    if o.type == "MESH":
        mat = bpy.data.materials.new("skin"); mat.diffuse_color = (0.62, 0.40, 0.31, 1.0)
        o.data.materials.clear(); o.data.materials.append(mat)
scene.render.filepath = out
bpy.ops.render.render(write_still=True)
print("rendered", out)
