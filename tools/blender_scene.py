"""The scene both Blender cross-checks set up (``blender_shadows.py``, ``blender_capture.py``), as the start
of the script they run in Blender's Python: the job (JSON, the last argument), impasto's glTF export
imported, Cycles on the CPU with the Standard view transform, a black world, and an orthographic camera
looking straight at the painting. It defines ``job``, ``scene`` and ``to_blender`` for what follows."""

SCENE = r"""
import json, math, sys
import bpy
from mathutils import Vector

job = json.loads(sys.argv[-1])
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=job["glb"])
scene = bpy.context.scene
scene.render.engine = "CYCLES"
scene.cycles.device = "CPU"
scene.cycles.samples = job["samples"]
scene.cycles.use_denoising = False
scene.cycles.seed = job.get("seed", 0)
scene.view_settings.view_transform = "Standard"
scene.view_settings.exposure = job.get("exposure", 0.0)
scene.render.resolution_x, scene.render.resolution_y = job["size"]
scene.render.resolution_percentage = 100
scene.render.image_settings.file_format = "PNG"
world = bpy.data.worlds.new("black")
world.color = (0.0, 0.0, 0.0)
scene.world = world
# impasto (x, y, z) is glTF (x, y, z); Blender's importer turns glTF's Y-up into Z-up: (x, -z, y)
to_blender = lambda v: Vector((v[0], -v[2], v[1]))
cam = bpy.data.cameras.new("front")
cam.type = "ORTHO"
cam.ortho_scale = job["ortho_scale"]
camera = bpy.data.objects.new("front", cam)
camera.location = to_blender((0.0, 0.0, 5.0))
camera.rotation_euler = (-to_blender((0.0, 0.0, 1.0))).to_track_quat("-Z", "Y").to_euler()
scene.collection.objects.link(camera)
scene.camera = camera
"""
