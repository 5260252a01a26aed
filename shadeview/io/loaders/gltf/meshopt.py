"""glTF's EXT_meshopt_compression, decoded with the ``meshoptimizer`` package (the optional extra
``shadeview[meshopt]``). No GL.

A compressed bufferView names, in its extension, the bytes of another buffer that hold its data encoded
(``buffer``, ``byteOffset``, ``byteLength``), how many elements of how many bytes they decode to (``count``,
``byteStride``), the codec (``mode``: ATTRIBUTES, TRIANGLES or INDICES) and a filter applied after it
(``filter``: NONE, OCTAHEDRAL, QUATERNION or EXPONENTIAL). ``decode_view`` gives the view's decoded bytes, which
``Buffers.view`` then serves to the accessors as if they were stored; the view's own buffer is a fallback,
often one with no data (``fallback: true``), read only where the decoder is missing.
"""

from __future__ import annotations

import numpy as np

from shadeview.core.errors import MeshError

NAME = "EXT_meshopt_compression"
INSTALL = "pip install shadeview[meshopt]"
MODES = ("ATTRIBUTES", "TRIANGLES", "INDICES")
FILTERS = ("NONE", "OCTAHEDRAL", "QUATERNION", "EXPONENTIAL")


def meshopt_of(item: dict) -> dict | None:
    """A bufferView's or buffer's EXT_meshopt_compression object, or None."""
    exts = item.get("extensions")
    ext = exts.get(NAME) if isinstance(exts, dict) else None
    return ext if isinstance(ext, dict) else None


def available() -> bool:
    try:
        import meshoptimizer  # noqa: F401
    except ImportError:
        return False
    return True


def decode_view(ext: dict, source: bytes, src: str, where: str) -> bytes:
    """The decoded bytes (``count`` × ``byteStride``) of a compressed view, ``source`` its encoded bytes."""
    import meshoptimizer as mo

    count, stride = ext.get("count"), ext.get("byteStride")
    mode, filt = ext.get("mode"), ext.get("filter", "NONE")
    if not (isinstance(count, int) and isinstance(stride, int) and count > 0 and stride > 0) \
            or mode not in MODES or filt not in FILTERS:
        raise MeshError(f"{src}: {where}.extensions.{NAME} has count {count!r}, byteStride {stride!r}, mode {mode!r}, "
                        f"filter {filt!r}: not a meshopt stream glTF defines")
    if (mode == "ATTRIBUTES" and stride % 4) or (mode != "ATTRIBUTES" and stride not in (2, 4)):
        raise MeshError(f"{src}: {where}.extensions.{NAME}: byteStride {stride} does not suit mode {mode}")
    try:
        if mode == "ATTRIBUTES":
            out = np.ascontiguousarray(mo.decode_vertex_buffer(count, stride, source)).view(np.uint8).reshape(-1)
            if filt == "OCTAHEDRAL":
                out = mo.decode_filter_oct(out, count, stride)
            elif filt == "QUATERNION":
                out = mo.decode_filter_quat(out, count, stride)
            elif filt == "EXPONENTIAL":
                out = mo.decode_filter_exp(out, count, stride)
        else:
            decode = mo.decode_index_buffer if mode == "TRIANGLES" else mo.decode_index_sequence
            # The package's destination is count uint32s whatever the size; 2-byte indices fill its first half.
            out = decode(count, stride, source)
            out = out.view(np.uint16)[:count] if stride == 2 else out
    except (RuntimeError, ValueError) as exc:
        raise MeshError(f"{src}: {where}'s meshopt data does not decode ({exc})") from None
    data = np.ascontiguousarray(out).tobytes()
    if len(data) != count * stride:
        raise MeshError(f"{src}: {where}'s meshopt data decodes to {len(data):,} bytes, not {count * stride:,}")
    return data
