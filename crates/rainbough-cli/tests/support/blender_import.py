# Imports a glTF file into Blender (headless) and prints one line,
# "RAINBOUGH {json}": the armatures, bones, meshes and actions it sees.
import bpy, json, sys
import numpy
# Debian 12 pairs Blender 3.4 with numpy 1.24, which dropped the alias
# np.bool that its glTF importer still uses.
if not hasattr(numpy, "bool"):
    numpy.bool = bool
path = sys.argv[sys.argv.index("--") + 1]
bpy.ops.import_scene.gltf(filepath=path)
arms = [o for o in bpy.data.objects if o.type == 'ARMATURE']
meshes = [o for o in bpy.data.objects if o.type == 'MESH']
acts = [(a.name, list(a.frame_range)) for a in bpy.data.actions]
print("RAINBOUGH " + json.dumps({"armatures": len(arms), "bones": sum(len(a.data.bones) for a in arms), "meshes": len(meshes), "actions": acts, "fps": bpy.context.scene.render.fps}))
