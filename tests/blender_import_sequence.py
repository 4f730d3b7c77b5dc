# Blender (3.4+) check of a handvdb .vdb sequence, run headless by tests/test_blender.cpp:
#   blender -b --factory-startup --python-exit-code 3 --python tests/blender_import_sequence.py \
#       -- SEQUENCE_DIR RESULT.json
# Imports DIR/hand_0001.vdb, ... as one volume sequence (the operator's sequence detection on the
# directory + files list, as the File > Import > OpenVDB dialog does), loads the grids of every
# frame, meshes the `skin` grid (else `bone`) with a Volume to Mesh modifier and writes what it
# found to RESULT.json for the test to check. Errors raise, which makes Blender exit with code 3.
import json
import os
import sys

import bpy

args = sys.argv[sys.argv.index("--") + 1:]
sequence_dir, result_path = os.path.abspath(args[0]), args[1]
files = sorted(f for f in os.listdir(sequence_dir)
               if f.startswith("hand_") and f.endswith(".vdb"))
if not files:
    raise RuntimeError("no hand_NNNN.vdb in " + sequence_dir)

bpy.ops.object.volume_import(filepath=os.path.join(sequence_dir, files[0]),
                             directory=sequence_dir + os.sep,
                             files=[{"name": f} for f in files],
                             use_sequence_detection=True, relative_path=False)
volume_object = bpy.context.view_layer.objects.active
volume = volume_object.data
volume.grids.load()
if not volume.grids.is_loaded:
    raise RuntimeError("grids not loaded: " + volume.grids.error_message)
grid_names = [g.name for g in volume.grids]
grid_types = {g.name: g.data_type for g in volume.grids}

scene = bpy.context.scene
frames = []
for frame in range(volume.frame_start, volume.frame_start + volume.frame_duration):
    scene.frame_set(frame)
    evaluated = volume_object.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    evaluated.grids.load()
    frames.append({"frame": frame,
                   "file": os.path.basename(evaluated.grids.frame_filepath),
                   "grids": sorted(g.name for g in evaluated.grids)})

mesh_grid = "skin" if "skin" in grid_names else "bone"
scene.frame_set(volume.frame_start)
mesh_object = bpy.data.objects.new("hand_" + mesh_grid, bpy.data.meshes.new("hand_" + mesh_grid))
scene.collection.objects.link(mesh_object)
modifier = mesh_object.modifiers.new("volume_to_mesh", "VOLUME_TO_MESH")
modifier.object = volume_object
modifier.grid_name = mesh_grid
modifier.threshold = 0.0  # level sets: the surface is the zero crossing (negative inside)
modifier.resolution_mode = "GRID"
evaluated_mesh = mesh_object.evaluated_get(bpy.context.evaluated_depsgraph_get()).to_mesh()
vertices = len(evaluated_mesh.vertices)
corners = [list(evaluated_mesh.vertices[i].co) for i in (0, vertices - 1)] if vertices else []

result = {
    "blender": bpy.app.version_string,
    "object": volume_object.name,
    "is_sequence": bool(volume.is_sequence),
    "frame_start": volume.frame_start,
    "frame_duration": volume.frame_duration,
    "grids": grid_names,
    "grid_types": grid_types,
    "frames": frames,
    "mesh_grid": mesh_grid,
    "mesh_vertices": vertices,
    "mesh_polygons": len(evaluated_mesh.polygons),
    "mesh_sample_vertices": corners,
}
with open(result_path, "w") as out:
    json.dump(result, out, indent=1)
print("handvdb blender check:", json.dumps({k: result[k] for k in
      ("is_sequence", "frame_duration", "grids", "mesh_grid", "mesh_vertices")}))
