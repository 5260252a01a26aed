"""glTF 2.0, read directly: a file's parts and cameras. No GL, no trimesh.

The package's modules, each over the one before: ``extensions`` (the table of
every extension the loader knows, and the check of a file's), ``buffers`` (its
bytes, views and accessors, bounds-checked), ``document`` (its JSON, checked),
``materials`` (its materials in the classic model's keys, with their pictures and
texture transforms), ``scene`` (its scene graph, instanced nodes and
primitives, each a ``records.RawPart``, and its cameras) and ``lights`` (its
KHR_lights_punctual lights, placed by their nodes).
"""

from __future__ import annotations

from shadeview.io.loaders.gltf.lights import read_lights
from shadeview.io.loaders.gltf.scene import read_cameras, read_parts

__all__ = ["read_cameras", "read_lights", "read_parts"]
