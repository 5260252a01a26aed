"""
The Khronos glTF sample models
==============================

Each Khronos sample model's own screenshot (image-based lighting), left, beside shadeview's render at the default
settings, right, under its verdict. Where ``SHADEVIEW_GLTF_SAMPLES`` names a checkout of the sample models this
script renders them (``benchmarks/gltf_gallery.py``, 82 models, about a minute); otherwise it shows the stored
picture, ``benchmarks/gltf_gallery.jpg``, made by the same script.
"""

import importlib.util
import os
from pathlib import Path

from PIL import Image

import shadeview

ROOT = Path(shadeview.__file__).resolve().parents[1]  # the checkout: benchmarks/ beside shadeview/
out = Path(os.environ.get("SHADEVIEW_EXAMPLES_OUT", "."))
samples = os.environ.get("SHADEVIEW_GLTF_SAMPLES")

sheet = out / "gltf_gallery.jpg"
if samples:
    spec = importlib.util.spec_from_file_location("gltf_gallery", ROOT / "benchmarks" / "gltf_gallery.py")
    gallery = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gallery)
    gallery.main([samples, "-o", str(sheet)])
else:
    sheet = ROOT / "benchmarks" / "gltf_gallery.jpg"
    print("SHADEVIEW_GLTF_SAMPLES is unset: the stored picture, benchmarks/gltf_gallery.jpg")
picture = out / "gltf_gallery.png"  # the gallery's pages show PNG
with Image.open(sheet) as im:
    im.convert("RGB").save(picture)
