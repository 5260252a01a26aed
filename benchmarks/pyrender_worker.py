"""pyrender side of benchmarks/frame_time.py: a worker that renders one frame per request.

Run by frame_time.py under a separate Python that has pyrender 0.1.45 (never
shadeview's environment), with PYOPENGL_PLATFORM=osmesa or egl set by the
caller. It needs only numpy and pyrender, not shadeview.

    python pyrender_worker.py SPEC.json

SPEC names the frame size and, per mesh, an .npz with the same data shadeview
draws (float32 positions relative to the mesh centre, float32 vertex normals,
uint32 faces) and the camera and light of shadeview's default scene. The worker
answers one JSON line per request line on stdin:

    {"cmd": "frame", "mesh": KEY}  ->  {"render_s": ..., "convert_s": ...}
    {"cmd": "check", "mesh": KEY}  ->  {"coverage": fraction of pixels with depth}
    {"cmd": "quit"}

``render_s`` is ``OffscreenRenderer.render`` (draw, then colour and depth read
back as uint8 RGB and float32 depth); ``convert_s`` is turning that colour into
a float32 (H, W, 3) array in [0, 1], the form shadeview returns. Timing happens
here so that the pipe between the processes is not counted.
"""

import json
import os
import sys
import time

import numpy as np
import pyrender


def build_scene(entry: dict) -> pyrender.Scene:
    data = np.load(entry["npz"])
    prim = pyrender.Primitive(positions=data["positions"], normals=data["normals"],
                              indices=data["faces"], mode=pyrender.constants.GLTF.TRIANGLES)
    scene = pyrender.Scene(bg_color=(0.0, 0.0, 0.0, 1.0), ambient_light=entry["ambient"])
    scene.add(pyrender.Mesh([prim]))
    cam = pyrender.PerspectiveCamera(yfov=entry["yfov"], aspectRatio=entry["aspect"],
                                     znear=entry["znear"], zfar=entry["zfar"])
    scene.add(cam, pose=np.array(entry["camera_pose"]))
    light_pose = np.eye(4)
    light_pose[:3, 3] = entry["light_position"]
    scene.add(pyrender.PointLight(color=(1.0, 1.0, 1.0), intensity=entry["light_intensity"]), pose=light_pose)
    return scene


def frame(renderer, scene) -> dict:
    t0 = time.perf_counter()
    color, _depth = renderer.render(scene)
    t1 = time.perf_counter()
    rgb = np.multiply(color, np.float32(1.0 / 255.0), dtype=np.float32)
    t2 = time.perf_counter()
    assert rgb.shape[2] == 3
    return {"render_s": t1 - t0, "convert_s": t2 - t1}


def info() -> dict:
    from OpenGL import GL

    return {"renderer": GL.glGetString(GL.GL_RENDERER).decode(), "version": GL.glGetString(GL.GL_VERSION).decode(),
            "pyrender": pyrender.__version__, "platform": os.environ.get("PYOPENGL_PLATFORM")}


def main() -> None:
    proto = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)  # anything a library prints goes to stderr, not into the protocol
    spec = json.load(open(sys.argv[1]))
    t0 = time.perf_counter()
    scenes = {key: build_scene(entry) for key, entry in spec["meshes"].items()}
    renderer = pyrender.OffscreenRenderer(spec["width"], spec["height"])
    renderer._platform.make_current()
    proto.write(json.dumps({"ready": True, "startup_s": time.perf_counter() - t0, **info()}) + "\n")
    for line in sys.stdin:
        req = json.loads(line)
        if req["cmd"] == "quit":
            break
        if req["cmd"] == "frame":
            reply = frame(renderer, scenes[req["mesh"]])
        else:
            _color, depth = renderer.render(scenes[req["mesh"]])
            reply = {"coverage": float((depth > 0).mean())}
        proto.write(json.dumps(reply) + "\n")
    renderer.delete()


if __name__ == "__main__":
    main()
