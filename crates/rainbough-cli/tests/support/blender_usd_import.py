# Imports a USD stage into Blender (headless) with its USD importer and
# prints one line, "RAINBOUGH {json}": the meshes, how each is animated
# (a mesh-sequence cache for time-sampled points, a transform cache for
# time-sampled transforms), the materials and the scene's frame range.
import bpy, json, sys

path = sys.argv[sys.argv.index("--") + 1]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.wm.usd_import(filepath=path)
meshes = [o for o in bpy.data.objects if o.type == 'MESH']
scene = bpy.context.scene
report = {
    "meshes": sorted(o.name for o in meshes),
    "point_caches": sorted(o.name for o in meshes
                           if any(m.type == 'MESH_SEQUENCE_CACHE' for m in o.modifiers)),
    "transform_caches": sorted(o.name for o in bpy.data.objects
                               if any(c.type == 'TRANSFORM_CACHE' for c in o.constraints)),
    "materials": sorted(m.name for m in bpy.data.materials),
    "frames": [scene.frame_start, scene.frame_end],
    "fps": scene.render.fps,
}
print("RAINBOUGH " + json.dumps(report))
