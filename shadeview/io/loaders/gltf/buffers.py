"""A glTF's bytes: its buffers (a .glb's BIN chunk, data: URIs, files beside it), their views, and the
numpy arrays its accessors make of them. No GL, no trimesh.

Every offset, length and stride is checked against the bytes it reads before
numpy sees it, so a file that lies about its sizes is a one-line MeshError,
never a numpy traceback. An accessor's min and max are not read: exporters get
them wrong, and the values themselves are at hand.
"""

from __future__ import annotations

import base64
import binascii
import os
import struct
from urllib.parse import unquote

import numpy as np

from shadeview.core.errors import MeshError
from shadeview.core.files import inside, read_regular
from shadeview.io.loaders.gltf import meshopt
from shadeview.model.mesh import DEFAULT_MAX_FACES, limit

# componentType -> little-endian numpy type (glTF 2.0, 3.6.2.2).
COMPONENTS = {5120: np.dtype("<i1"), 5121: np.dtype("<u1"), 5122: np.dtype("<i2"), 5123: np.dtype("<u2"),
              5125: np.dtype("<u4"), 5126: np.dtype("<f4")}
WIDTHS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
JSON_CHUNK, BIN_CHUNK = 0x4E4F534A, 0x004E4942


def read_container(path: str) -> tuple[bytes, bytes | None]:
    """(the JSON text, the BIN chunk or None) of a .gltf or .glb file, or a MeshError saying why not."""
    try:
        with open(path, "rb") as fh:
            data = fh.read()
    except OSError as exc:
        raise MeshError(f"{path}: cannot read ({exc.strerror})") from None
    if not (path.lower().endswith(".glb") or data[:4] == b"glTF"):
        return data, None
    if len(data) < 20 or data[:4] != b"glTF":
        raise MeshError(f"{path}: not a binary glTF file (no glTF header)")
    version, declared = struct.unpack_from("<II", data, 4)
    if version != 2:
        raise MeshError(f"{path}: binary glTF version {version} is not supported (glTF 2.0 only)")
    if declared != len(data):  # glTF 2.0, 4.4.2: the header's length is the whole file's, header and chunks
        raise MeshError(f"{path}: its header gives a length of {declared:,} bytes, but the file holds "
                        f"{len(data):,} (a truncated, padded or forged binary glTF)")
    length, kind = struct.unpack_from("<II", data, 12)
    if kind != JSON_CHUNK or 20 + length > len(data):
        raise MeshError(f"{path}: a truncated or malformed binary glTF (its JSON chunk is missing)")
    text, rest = data[20:20 + length], 20 + length + (-length % 4)
    binary = None
    if rest + 8 <= len(data):
        size, kind = struct.unpack_from("<II", data, rest)
        if kind == BIN_CHUNK:
            if rest + 8 + size > len(data):
                raise MeshError(f"{path}: a truncated binary glTF (its BIN chunk is cut short)")
            binary = data[rest + 8:rest + 8 + size]
    return text, binary


def _int(value, what: str, src: str, lo: int = 0) -> int:
    """A whole number of the file's JSON at least ``lo``, or a one-line MeshError naming it."""
    if isinstance(value, bool) or not isinstance(value, int) or value < lo:
        raise MeshError(f"{src}: {what} must be a whole number >= {lo}, got {value!r}")
    return value


class MissingFile(MeshError):
    """A file a glTF names that is not there: fatal for a buffer, a warning for a picture."""


class Buffers:
    """The file's buffers, read on first use, and the arrays of its accessors."""

    def __init__(self, doc: dict, src: str, binary: bytes | None):
        self.doc, self.src, self.binary = doc, src, binary
        self.folder = os.path.dirname(os.path.abspath(src))
        self._buffers: dict[int, bytes] = {}
        # Accessor index -> values a decoder gave them (``draco``): read as if stored, sparse and normalized alike.
        self.decoded: dict[int, np.ndarray] = {}
        self._meshopt: dict[int, bytes] = {}  # bufferView index -> its decoded bytes (EXT_meshopt_compression)

    def item(self, kind: str, index, what: str | None = None) -> dict:
        """``doc[kind][index]``, checked to exist and be an object."""
        items = self.doc.get(kind)
        if not isinstance(items, list) or isinstance(index, bool) or not isinstance(index, int) \
                or not 0 <= index < len(items) or not isinstance(items[index], dict):
            raise MeshError(f"{self.src}: {what or kind} names {kind}[{index!r}], which the file does not hold")
        return items[index]

    def buffer(self, index: int) -> bytes:
        if index not in self._buffers:
            self._buffers[index] = self._read_buffer(index)
        return self._buffers[index]

    def _read_buffer(self, index: int) -> bytes:
        buf = self.item("buffers", index, "a bufferView")
        uri = buf.get("uri")
        if uri is None:
            if index != 0 or self.binary is None:
                raise MeshError(f"{self.src}: buffers[{index}] has no uri and no binary chunk to stand for it")
            data = self.binary
        else:
            data = self.uri_bytes(uri, f"buffers[{index}]")
        length = _int(buf.get("byteLength"), f"buffers[{index}].byteLength", self.src)
        if len(data) < length:
            raise MeshError(f"{self.src}: buffers[{index}] holds {len(data):,} bytes, not the {length:,} it declares")
        return data

    def uri_bytes(self, uri, what: str) -> bytes:
        """The bytes a URI names: a data: URI's, or a file's beside the glTF (percent-decoded)."""
        if not isinstance(uri, str):
            raise MeshError(f"{self.src}: {what} has a uri that is not a string")
        if uri.startswith("data:"):
            head, _, body = uri.partition(",")
            try:
                return base64.b64decode(body, validate=True) if head.endswith(";base64") else unquote(body).encode()
            except (binascii.Error, ValueError):
                raise MeshError(f"{self.src}: {what} has a data: URI that is not valid base64") from None
        target = inside(self.src, unquote(uri))  # a URI: a space is %20, and so on; held to the file's folder
        try:
            return read_regular(target, name=f"{self.src}: {what}: {uri}")
        except OSError:
            raise MissingFile(f"{self.src}: {what} names {uri}, which is not beside the file") from None

    def view(self, index) -> tuple[memoryview, int | None]:
        """(the bytes of bufferViews[index], its byteStride or None), checked to lie inside its buffer; a
        meshopt-compressed view's decoded bytes (``meshopt``)."""
        v = self.item("bufferViews", index, "an accessor or image")
        if meshopt.meshopt_of(v) is not None:
            decoded = self._meshopt_view(index, v)
            if decoded is not None:
                return memoryview(decoded), v.get("byteStride")
        data = self.buffer(_int(v.get("buffer"), f"bufferViews[{index}].buffer", self.src))
        start = _int(v.get("byteOffset", 0), f"bufferViews[{index}].byteOffset", self.src)
        length = _int(v.get("byteLength"), f"bufferViews[{index}].byteLength", self.src, 1)
        if start + length > len(data):
            raise MeshError(f"{self.src}: bufferViews[{index}] reads past the end of its buffer")
        stride = v.get("byteStride")
        stride = None if stride is None else _int(stride, f"bufferViews[{index}].byteStride", self.src, 4)
        return memoryview(data)[start:start + length], stride

    def _meshopt_view(self, index: int, v: dict) -> bytes | None:
        """A compressed view's decoded bytes, decoded once; None where the decoder is missing and the view's own
        buffer holds the fallback; a one-line MeshError naming the extra where it holds none."""
        if index in self._meshopt:
            return self._meshopt[index]
        ext, where = meshopt.meshopt_of(v), f"bufferViews[{index}]"
        if not meshopt.available():
            b = v.get("buffer")
            fallback = self.item("buffers", b, where) if isinstance(b, int) else {}
            empty = "uri" not in fallback and (b != 0 or self.binary is None)  # a buffer of no bytes at all
            if (meshopt.meshopt_of(fallback) or {}).get("fallback") or empty:
                raise MeshError(f"{self.src}: {where} is meshopt-compressed ({meshopt.NAME}); decoding it needs the "
                                f"meshoptimizer package: {meshopt.INSTALL}")
            return None
        data = self.buffer(_int(ext.get("buffer"), f"{where}.extensions.{meshopt.NAME}.buffer", self.src))
        start = _int(ext.get("byteOffset", 0), f"{where}.extensions.{meshopt.NAME}.byteOffset", self.src)
        length = _int(ext.get("byteLength"), f"{where}.extensions.{meshopt.NAME}.byteLength", self.src, 1)
        if start + length > len(data):
            raise MeshError(f"{self.src}: {where}.extensions.{meshopt.NAME} reads past the end of its buffer")
        count = ext.get("count")
        if isinstance(count, int) and count > 3 * limit("SHADEVIEW_MAX_FACES", DEFAULT_MAX_FACES):
            raise MeshError(f"{self.src}: {where}.extensions.{meshopt.NAME} holds {count:,} elements, past the limit")
        self._meshopt[index] = meshopt.decode_view(ext, bytes(data[start:start + length]), self.src, where)
        return self._meshopt[index]

    def accessor(self, index, what: str) -> np.ndarray:
        """Accessor ``index`` as an (count, width) array: floats (normalized integers made [0, 1] or
        [-1, 1]) or integers as stored, its sparse substitutions applied."""
        acc = self.item("accessors", index, what)
        name = f"accessors[{index}]"
        dtype = COMPONENTS.get(acc.get("componentType"))
        width = WIDTHS.get(acc.get("type"))
        if dtype is None or width is None:
            raise MeshError(f"{self.src}: {name} has componentType {acc.get('componentType')!r} and type "
                            f"{acc.get('type')!r}, which glTF does not define")
        count = _int(acc.get("count"), f"{name}.count", self.src, 1)
        cap = 3 * limit("SHADEVIEW_MAX_FACES", DEFAULT_MAX_FACES)  # a count no face limit could use
        if count > cap:
            raise MeshError(f"{self.src}: {name} holds {count:,} elements, past the limit of {cap:,} "
                            "(three per face of SHADEVIEW_MAX_FACES)")
        if isinstance(index, int) and index in self.decoded:
            values = self.decoded[index]
            if values.shape[1] != width:
                raise MeshError(f"{self.src}: {name} is {acc.get('type')}, but its decoded data has {values.shape[1]} "
                                "components")
        elif "bufferView" in acc:
            values = self._strided(acc, name, dtype, width, count)
        else:  # no bufferView: zeros, which a sparse substitution fills in
            values = np.zeros((count, width), dtype)
        if isinstance(acc.get("sparse"), dict):
            values = self._sparse(acc["sparse"], name, values)
        if acc.get("normalized") and dtype.kind in "iu":
            bits = 8 * dtype.itemsize - (dtype.kind == "i")
            return np.maximum(values.astype(np.float64) / (2**bits - 1), -1.0)  # glTF 2.0, 3.11
        return values.astype(np.float64) if dtype.kind == "f" else values

    def _strided(self, acc: dict, name: str, dtype: np.dtype, width: int, count: int,
                 view=None, offset_key: str = "byteOffset") -> np.ndarray:
        """``count`` elements of ``width`` components read from a bufferView, checked to lie inside it."""
        data, stride = self.view(acc["bufferView"] if view is None else view)
        offset = _int(acc.get(offset_key, 0), f"{name}.{offset_key}", self.src)
        element = dtype.itemsize * width
        stride = stride or element
        if offset + stride * (count - 1) + element > len(data):
            raise MeshError(f"{self.src}: {name} reads past the end of its bufferView ({count:,} elements of "
                            f"{element} bytes, every {stride} bytes from byte {offset}, in {len(data):,})")
        raw = np.ndarray((count, width), dtype, buffer=data, offset=offset, strides=(stride, dtype.itemsize))
        return raw.copy()

    def _sparse(self, sparse: dict, name: str, values: np.ndarray) -> np.ndarray:
        """``values`` with the sparse substitutions applied (glTF 2.0, 3.6.2.3): indices, then values."""
        n = _int(sparse.get("count"), f"{name}.sparse.count", self.src, 1)
        indices, subs = sparse.get("indices"), sparse.get("values")
        if not isinstance(indices, dict) or not isinstance(subs, dict):
            raise MeshError(f"{self.src}: {name}.sparse needs indices and values")
        kind = COMPONENTS.get(indices.get("componentType"))
        if kind is None or kind.kind != "u":
            raise MeshError(f"{self.src}: {name}.sparse.indices has componentType "
                            f"{indices.get('componentType')!r}; expected an unsigned integer type")
        at = self._strided(indices, f"{name}.sparse.indices", kind, 1, n, view=indices.get("bufferView"))[:, 0]
        if at.size and int(at.max()) >= len(values):
            raise MeshError(f"{self.src}: {name}.sparse.indices reach {int(at.max())}, past its {len(values):,} elements")
        new = self._strided(subs, f"{name}.sparse.values", values.dtype, values.shape[1], n, view=subs.get("bufferView"))
        values = values.copy()
        values[at.astype(np.int64)] = new
        return values
