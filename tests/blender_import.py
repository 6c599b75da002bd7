# Imports a glTF file into Blender (headless) and prints what arrived, as a
# check that the export loads in Blender. Not run by `cargo test` (Blender is
# not on a fresh machine); run by hand:
#   blender --background --factory-startup --python tests/blender_import.py -- FILE.glb
import sys

import bpy
import numpy

# Debian's Blender 3.4 glTF importer still uses numpy.bool, which newer numpy
# removed; give it back so the importer itself runs.
if not hasattr(numpy, "bool"):
    numpy.bool = bool

path = sys.argv[sys.argv.index("--") + 1]
bpy.ops.wm.read_factory_settings(use_empty=True)
result = bpy.ops.import_scene.gltf(filepath=path)
meshes = [o for o in bpy.data.objects if o.type == "MESH"]
actions = list(bpy.data.actions)
frames = max((a.frame_range[1] for a in actions), default=0)
tip = bpy.data.objects.get("index_tip")
print(f"BLENDER import={result} objects={len(bpy.data.objects)} meshes={len(meshes)} "
      f"actions={len(actions)} last_frame={frames:.0f} index_tip={'yes' if tip else 'no'}")
if result != {"FINISHED"} or not meshes or not actions:
    sys.exit(1)
