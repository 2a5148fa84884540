# Imports a glTF file into Blender (headless) and prints one line,
# "RAINBOUGH {json}": the armatures, bones, meshes and actions it sees, and
# the look: materials (image textures, whether alpha is wired, blend
# method, transmission and IOR), cameras, lights and the scene's extras.
import bpy, json, sys
import numpy
# Debian 12 pairs Blender 3.4 with numpy 1.24, which dropped the alias
# np.bool that its glTF importer still uses.
if not hasattr(numpy, "bool"):
    numpy.bool = bool
path = sys.argv[sys.argv.index("--") + 1]
# An empty scene: the factory cube, camera and light would be counted.
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=path)
arms = [o for o in bpy.data.objects if o.type == 'ARMATURE']
meshes = [o for o in bpy.data.objects if o.type == 'MESH']
acts = [(a.name, list(a.frame_range)) for a in bpy.data.actions]


def principled(mat):
    for n in mat.node_tree.nodes if mat.use_nodes else []:
        if n.type == 'BSDF_PRINCIPLED':
            return n
    return None


def material(mat):
    bsdf = principled(mat)
    out = {"blend_method": mat.blend_method, "images": [], "alpha_linked": False,
           "normal_map": False, "transmission": None, "ior": None}
    if bsdf is None:
        return out
    for n in mat.node_tree.nodes:
        if n.type == 'TEX_IMAGE' and n.image is not None:
            out["images"].append([n.image.name, list(n.image.size)])
        if n.type == 'NORMAL_MAP':
            out["normal_map"] = True
    out["alpha_linked"] = bsdf.inputs["Alpha"].is_linked
    out["transmission"] = bsdf.inputs["Transmission"].default_value
    out["ior"] = bsdf.inputs["IOR"].default_value
    return out


scene = bpy.context.scene
report = {
    "armatures": len(arms),
    "bones": sum(len(a.data.bones) for a in arms),
    "meshes": len(meshes),
    "mesh_data": len({o.data.name for o in meshes}),
    "actions": acts,
    "fps": scene.render.fps,
    "materials": {m.name: material(m) for m in bpy.data.materials if m.node_tree},
    "cameras": [[o.name, o.data.angle_x, o.data.angle_y, list(o.location)]
                for o in bpy.data.objects if o.type == 'CAMERA'],
    "lights": [[o.name, o.data.type, o.data.energy] for o in bpy.data.objects
               if o.type == 'LIGHT'],
    "extras": {k: scene[k] for k in scene.keys() if k == "frame_rate"},
}
print("RAINBOUGH " + json.dumps(report))
