"""Imports a glTF file with Blender's importer and samples the rotation
fcurves of every animated object, the way Blender plays them back.

    python sample_rotations.py FILE FPS STEP OUT.json

Sets the scene to FPS before importing (so glTF time t lands on frame t*FPS),
then evaluates each object's rotation_quaternion fcurves every STEP frames
from its first to its last key. Writes {object name: [[t, x, y, z, w], ...]}
with quaternions converted back to glTF axes and normalised, which is what
Blender shows: its fcurves lerp the components and the matrix normalises.
"""

import json
import sys

import bpy

argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
path, fps, step, out = argv[0], int(argv[1]), float(argv[2]), argv[3]

bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.fps = fps
scene.render.fps_base = 1.0
options = {"filepath": path, "bone_heuristic": "BLENDER"}
if "disable_bone_shape" in bpy.ops.import_scene.gltf.get_rna_type().properties:
    options["disable_bone_shape"] = True
bpy.ops.import_scene.gltf(**options)


def fcurves_of(obj):
    ad = obj.animation_data
    if ad is None or ad.action is None:
        return []
    act = ad.action
    slot = getattr(ad, "action_slot", None)
    if hasattr(act, "layers") and slot is not None:
        for layer in act.layers:
            for strip in layer.strips:
                bag = strip.channelbag(slot)
                if bag is not None:
                    return list(bag.fcurves)
        return []
    return list(act.fcurves)


result = {}
for obj in bpy.data.objects:
    curves = {fc.array_index: fc for fc in fcurves_of(obj) if fc.data_path == "rotation_quaternion"}
    if len(curves) != 4:
        continue
    first = min(kp.co[0] for fc in curves.values() for kp in fc.keyframe_points)
    last = max(kp.co[0] for fc in curves.values() for kp in fc.keyframe_points)
    samples = []
    frame = first
    while frame <= last + 1e-9:
        w, x, y, z = (curves[i].evaluate(frame) for i in range(4))
        # Blender (W, X, Y, Z) -> glTF (x, y, z, w) = (X, Z, -Y, W)
        q = [x, z, -y, w]
        n = sum(c * c for c in q) ** 0.5
        samples.append([frame / fps] + [c / n for c in q])
        frame += step
    result[obj.name] = samples

with open(out, "w") as f:
    json.dump(result, f)
print("RESULT_OK", len(result))
