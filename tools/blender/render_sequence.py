# Renders frames of a handvdb .vdb sequence in Blender (3.4+), headless:
#   blender -b --factory-startup --python tools/blender/render_sequence.py -- \
#       SEQUENCE_DIR OUT.png [FRAME,FRAME,...] [WIDTH HEIGHT SAMPLES]
# Imports DIR/hand_0001.vdb, ... as one volume sequence, scales it from mm to Blender's metres,
# turns every organ level set (grids without "density" in the name) into a surface with a Volume
# to Mesh modifier (threshold 0: the zero crossing), gives each organ its handvdb colour (skin
# semi-transparent), looks at the palm (palmar view, fingers up, thumb right) with an orthographic
# camera framed on the first frame's hand, renders the frames with Cycles on the CPU and writes
# them side by side into OUT.png. docs/blender-houdini.md shows the result.
import os
import sys

import bpy
from mathutils import Matrix, Vector

args = sys.argv[sys.argv.index("--") + 1:]
sequence_dir, out_path = os.path.abspath(args[0]), os.path.abspath(args[1])
frames = [int(f) for f in args[2].split(",")] if len(args) > 2 else [1]
width, height, samples = (int(a) for a in args[3:6]) if len(args) > 5 else (240, 360, 16)

ORGAN_COLORS = {"bone": (236, 229, 206), "tendon": (232, 196, 58), "muscle": (186, 38, 38),
                "skin": (226, 178, 146)}

# An empty scene (factory startup has a cube, a light and a camera around the origin).
for obj in list(bpy.data.objects):
    bpy.data.objects.remove(obj)

files = sorted(f for f in os.listdir(sequence_dir) if f.startswith("hand_") and f.endswith(".vdb"))
bpy.ops.object.volume_import(filepath=os.path.join(sequence_dir, files[0]),
                             directory=sequence_dir + os.sep,
                             files=[{"name": f} for f in files], relative_path=False)
volume_object = bpy.context.view_layer.objects.active
volume_object.scale = (0.001, 0.001, 0.001)  # handvdb works in mm
volume_object.hide_render = True
volume = volume_object.data
volume.grids.load()
organs = [g.name for g in volume.grids if "density" not in g.name]

scene = bpy.context.scene
scene.frame_set(frames[0])
for organ in organs:
    mesh_object = bpy.data.objects.new(organ, bpy.data.meshes.new(organ))
    scene.collection.objects.link(mesh_object)
    modifier = mesh_object.modifiers.new("volume_to_mesh", "VOLUME_TO_MESH")
    modifier.object = volume_object
    modifier.grid_name = organ
    modifier.threshold = 0.0
    modifier.use_smooth_shade = True
    material = bpy.data.materials.new(organ)
    material.use_nodes = True
    nodes = material.node_tree.nodes
    nodes.clear()
    bsdf = nodes.new("ShaderNodeBsdfPrincipled")
    material.node_tree.links.new(bsdf.outputs["BSDF"],
                                 nodes.new("ShaderNodeOutputMaterial").inputs["Surface"])
    r, g, b = (c / 255.0 for c in ORGAN_COLORS.get(organ, (128, 128, 128)))
    bsdf.inputs["Base Color"].default_value = (r ** 2.2, g ** 2.2, b ** 2.2, 1.0)
    bsdf.inputs["Roughness"].default_value = 0.6
    if organ == "skin":
        bsdf.inputs["Alpha"].default_value = 0.35
        material.blend_method = "BLEND"
    mesh_object.data.materials.append(material)

# Frame the camera on the first frame's organs (world bounds of the evaluated meshes).
depsgraph = bpy.context.evaluated_depsgraph_get()
points = []
for organ in organs:
    evaluated = bpy.data.objects[organ].evaluated_get(depsgraph)
    points += [evaluated.matrix_world @ v.co for v in evaluated.to_mesh().vertices]
lo = Vector([min(p[i] for p in points) for i in range(3)])
hi = Vector([max(p[i] for p in points) for i in range(3)])
centre, size = (lo + hi) / 2, hi - lo

# Palmar view: the palm faces -Z, so look along +Z; fingers (-Y) up; thumb (+X) on the right.
forward, up = Vector((0, 0, 1)), Vector((0, -1, 0))
right = forward.cross(up)
camera_data = bpy.data.cameras.new("camera")
camera_data.type = "ORTHO"
camera_data.ortho_scale = 1.1 * max(size.y, size.x * height / width)
camera = bpy.data.objects.new("camera", camera_data)
camera.matrix_world = Matrix.Translation(centre - forward * 1.0) @ Matrix(
    (right, up, -forward)).transposed().to_4x4()
camera_data.clip_end = 10.0
scene.collection.objects.link(camera)
scene.camera = camera

sun = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN"))
sun.data.energy = 3.0
sun.matrix_world = Matrix.Translation(centre) @ (
    Matrix.Rotation(-0.5, 4, "X") @ Matrix.Rotation(0.4, 4, "Y") @ Matrix.Rotation(3.14159, 4, "X"))
scene.collection.objects.link(sun)
world = bpy.data.worlds.new("world")
world.use_nodes = True
world.node_tree.nodes.clear()
background = world.node_tree.nodes.new("ShaderNodeBackground")
world.node_tree.links.new(background.outputs["Background"],
                          world.node_tree.nodes.new("ShaderNodeOutputWorld").inputs["Surface"])
background.inputs["Color"].default_value = (0.2, 0.2, 0.21, 1.0)
background.inputs["Strength"].default_value = 0.8
scene.world = world

scene.render.engine = "CYCLES"
scene.cycles.device = "CPU"
scene.cycles.samples = samples
scene.cycles.use_denoising = False
scene.render.resolution_x, scene.render.resolution_y = width, height
scene.render.resolution_percentage = 100
scene.render.image_settings.file_format = "PNG"
scene.render.image_settings.color_mode = "RGB"

tiles = []
for frame in frames:
    scene.frame_set(frame)
    path = out_path + ".frame%04d.png" % frame
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)
    image = bpy.data.images.load(path)
    tiles.append(list(image.pixels))
    os.remove(path) if not os.environ.get("HANDVDB_KEEP_FRAMES") else None

# Side by side, row by row (Blender's pixels are RGBA floats, bottom row first).
row = 4 * width
pixels = []
for y in range(height):
    for tile in tiles:
        pixels += tile[y * row:(y + 1) * row]
sheet = bpy.data.images.new("sheet", width * len(tiles), height)
sheet.pixels = pixels
sheet.filepath_raw = out_path
sheet.file_format = "PNG"
sheet.save()
print("handvdb: rendered frames", frames, "of", len(files), "organs", organs, "->", out_path)
