# Renders one frame of a glTF file with Cycles (CPU), as a new user would
# after importing it: the scene's frame rate set from the file's extras,
# the file's camera and light, a grey world. Used for docs/interchange.md:
#   blender -b --factory-startup --python blender_render.py -- anim.glb 45 out.png
import bpy, sys
import numpy
if not hasattr(numpy, "bool"):
    numpy.bool = bool
args = sys.argv[sys.argv.index("--") + 1:]
path, frame, out = args[0], int(args[1]), args[2]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=path)
scene = bpy.context.scene
# glTF keys are seconds; the importer turns them into frames at the
# scene's rate, so the rate is set before a second import.
fps = int(round(scene.get("frame_rate", 24)))
if fps != scene.render.fps:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.context.scene.render.fps = fps
    bpy.ops.import_scene.gltf(filepath=path)
    scene = bpy.context.scene
scene.camera = next(o for o in scene.objects if o.type == 'CAMERA')
scene.render.engine = 'CYCLES'
scene.cycles.device = 'CPU'
scene.cycles.samples = int(args[3]) if len(args) > 3 else 16
# Debian's Blender has no OpenImageDenoise.
scene.cycles.use_denoising = False
scene.render.resolution_x, scene.render.resolution_y = 400, 300
scene.render.resolution_percentage = 100
world = bpy.data.worlds.new("sky")
world.use_nodes = True
world.node_tree.nodes["Background"].inputs[0].default_value = (0.3, 0.34, 0.4, 1)
scene.world = world
scene.frame_set(frame)
scene.render.filepath = out
bpy.ops.render.render(write_still=True)
