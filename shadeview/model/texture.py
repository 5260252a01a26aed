"""A diffuse texture: the picture as a file holds it, and how it wraps. No GL.

The image is 8-bit sRGB, row 0 at the top of the picture, as Pillow and every
file format give it; the renderer uploads it as an sRGB texture, so the GPU
decodes each texel to linear before it filters (GL's rule), mipmapped and
filtered trilinearly (anisotropically where the GL has it). Texture
coordinates follow OBJ's and GL's convention: v = 0 at the bottom. A picture
with an alpha channel keeps it apart (``alpha``): it is opacity, linear, never
sRGB-decoded, and read only by a material whose alpha_mode is mask or blend.
"""

from __future__ import annotations

import contextlib
import io
import threading
import warnings
from dataclasses import dataclass

import numpy as np

from shadeview.core.errors import MeshError
from shadeview.core.files import open_regular

WRAPS = ("repeat", "clamp", "mirror")  # GL's REPEAT, CLAMP_TO_EDGE and MIRRORED_REPEAT
# Pictures are checked from their header before they are decoded (README: "Limits"): a side past the GL's
# texture limit (llvmpipe's, and most GPUs') could not be uploaded, and a picture costs about 32 bytes a pixel
# at the peak of a render (measured: 4096² 0.65 GB, 8192×4096 1.2 to 1.3 GB, 8192² 2.3 GB), so past 2²⁵ pixels
# (8192×4096) one is refused rather than risking a kill.
MAX_PICTURE_SIDE = 16384
DEFAULT_MAX_PICTURE_PIXELS = 1 << 25
_BOMB_LOCK = threading.Lock()


@dataclass(frozen=True, eq=False)
class Texture:
    image: np.ndarray  # (H, W, 3) uint8, sRGB-encoded, row 0 at the top
    wrap_u: str = "repeat"
    wrap_v: str = "repeat"
    source: str = "<texture>"
    uv_set: int = 0  # which of the mesh's texture coordinates it reads: 0 its uvs, 1 its uvs2
    alpha: np.ndarray | None = None  # (H, W) uint8, linear opacity; from an RGBA image's fourth channel

    def __post_init__(self):
        img = np.asarray(self.image)
        if img.ndim == 3 and img.shape[2] == 4:
            if self.alpha is None:
                object.__setattr__(self, "alpha", img[..., 3])
            img = img[..., :3]
        if img.ndim == 2:
            img = np.repeat(img[..., None], 3, axis=2)
        if img.ndim != 3 or img.shape[2] != 3 or img.shape[0] < 1 or img.shape[1] < 1:
            raise MeshError(f"{self.source}: a texture must be an (H, W, 3) image, got {np.shape(self.image)}")
        if img.dtype != np.uint8:
            raise MeshError(f"{self.source}: a texture must hold 8-bit values, got {img.dtype}")
        for name in ("wrap_u", "wrap_v"):
            if getattr(self, name) not in WRAPS:
                raise MeshError(f"{self.source}: {name} must be one of {', '.join(WRAPS)}, got {getattr(self, name)!r}")
        if self.uv_set not in (0, 1) or isinstance(self.uv_set, bool):
            raise MeshError(f"{self.source}: uv_set must be 0 or 1, got {self.uv_set!r}")
        object.__setattr__(self, "image", np.ascontiguousarray(img))
        if self.alpha is not None:
            alpha = np.asarray(self.alpha)
            if alpha.shape != img.shape[:2] or alpha.dtype != np.uint8:
                raise MeshError(f"{self.source}: a texture's alpha must be (H, W) uint8 like its image, "
                                f"got {alpha.shape} {alpha.dtype}")
            object.__setattr__(self, "alpha", np.ascontiguousarray(alpha))

    @classmethod
    def open(cls, path, wrap_u: str = "repeat", wrap_v: str = "repeat") -> "Texture":
        from PIL import UnidentifiedImageError

        try:
            with open_picture_file(str(path)) as im:
                pixels = np.asarray(im.convert("RGBA" if has_alpha(im) else "RGB"))
        except (OSError, UnidentifiedImageError, ValueError) as exc:
            raise MeshError(f"{path}: cannot read the texture ({exc})") from None
        return cls(pixels, wrap_u, wrap_v, source=str(path))


@dataclass(frozen=True, eq=False)
class MaterialMaps:
    """glTF's material pictures read as data (linear, never sRGB-decoded), per texel where the shading model
    evaluates (per pixel in Phong, per vertex in Gouraud, per facet centroid in flat): the
    metallicRoughnessTexture (B the metallic, G the roughness, each times the material's factor) and the
    occlusionTexture (R; the ambient term is multiplied by 1 + strength·(R − 1), glTF's definition). Read by
    illumination "pbr", and by the classic mapping of glTF's factors under "phong" and "blinn" (kd, ks and n
    per texel: brdf_pars.glsl's classic_set_texel). Thin glass's two (read only where the material transmits,
    under "pbr"): KHR_materials_transmission's transmissionTexture (R; t = transmission·R) and
    KHR_materials_volume's thicknessTexture (G; the thickness is thickness·G, so
    T = attenuation_color^(thickness·G/attenuation_distance)).

    ``textures``, where set, is (the texture phong and blinn read, the one pbr reads): a specular-glossiness
    material's diffuse picture and the base colour converted from it per texel. ``Scene`` gives the object
    the one its material's illumination reads."""

    metallic_roughness: Texture | None = None
    occlusion: Texture | None = None
    occlusion_strength: float = 1.0
    transmission: Texture | None = None
    thickness: Texture | None = None
    textures: tuple[Texture | None, Texture | None] | None = None

    def __bool__(self) -> bool:
        return any(p is not None for p in (self.metallic_roughness, self.occlusion, self.transmission,
                                           self.thickness))


@contextlib.contextmanager
def open_picture_file(source, name: str | None = None):
    """A PIL image of a picture (a path, opened only if it is a regular file, or the bytes of one), not yet
    decoded: its header's size has passed ``check_picture_size``; the file is closed when the block ends.
    OSError, UnidentifiedImageError and ValueError (missing, unreadable) are the caller's to word; a picture
    too large or no regular file is a MeshError."""
    from PIL import Image

    name = name or (source if isinstance(source, str) else "<picture>")
    with (io.BytesIO(source) if isinstance(source, (bytes, bytearray, memoryview)) else open_regular(source)) as fh:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)  # our own limit says it in one line
            try:
                im = Image.open(fh)
            except Image.DecompressionBombError:  # past twice Pillow's limit: read the size alone to say so
                fh.seek(0)
                with _BOMB_LOCK:
                    saved, Image.MAX_IMAGE_PIXELS = Image.MAX_IMAGE_PIXELS, None
                    try:
                        im = Image.open(fh)
                    finally:
                        Image.MAX_IMAGE_PIXELS = saved
        with im:
            check_picture_size(im.size, name)
            yield im


def check_picture_size(size: tuple[int, int], name: str) -> None:
    """Refuse, in one line, a picture past MAX_PICTURE_SIDE a side or SHADEVIEW_MAX_PICTURE_PIXELS in all."""
    from shadeview.model.mesh import limit

    w, h = size
    cap = limit("SHADEVIEW_MAX_PICTURE_PIXELS", DEFAULT_MAX_PICTURE_PIXELS)
    if max(w, h) > MAX_PICTURE_SIDE or w * h > cap:
        raise MeshError(f"{name}: the picture is {w}×{h}, past the limits of {MAX_PICTURE_SIDE:,} pixels a side "
                        f"(the GL's texture size) and {cap:,} pixels in all (SHADEVIEW_MAX_PICTURE_PIXELS); "
                        "it is not decoded")


def check_picture(path: str, name: str | None = None) -> None:
    """Check a picture file's header as ``open_picture_file`` does, without decoding it; a missing or
    unreadable one passes (its reader says so)."""
    from PIL import UnidentifiedImageError

    try:
        with open_picture_file(path, name):
            pass
    except (OSError, UnidentifiedImageError, ValueError):
        pass


def has_alpha(image) -> bool:
    """Whether a PIL image carries opacity: an alpha band, or a palette's or grey picture's transparency."""
    return "A" in image.getbands() or "transparency" in image.info


def sample(texture: Texture, uv, *, decode: bool) -> np.ndarray:
    """The GL's LINEAR filter on level 0 at coordinates uv (..., 2), RGB (..., 3) in float64: what a pixel of a
    magnified picture reads, for the host's twin of a shader (the pixel inspector). ``decode``: the texels
    decoded from sRGB before they are weighed (an sRGB texture); else as stored, through half floats, as the
    renderer uploads them. Texel (i, j) has its centre at ((i + 0.5) / W, (j + 0.5) / H) from the bottom left."""
    from shadeview.core import srgb

    img = texture.image[::-1].astype(np.float64) / 255.0  # row 0 = the bottom, v = 0
    img = srgb.decode(img) if decode else img.astype(np.float16).astype(np.float64)
    return _linear(texture, img, uv)


def alpha_at(texture: Texture, uv, *, srgb: bool) -> np.ndarray:
    """The opacity (linear) under the GL's LINEAR filter on level 0 at uv (..., 2): where the inspector's shadow
    ray meets a mask. As the renderer uploads it: 8 bits beside sRGB texels (``srgb``), else half floats."""
    a = texture.alpha[::-1, :, None].astype(np.float64) / 255.0
    return _linear(texture, a if srgb else a.astype(np.float16).astype(np.float64), uv)[..., 0]


def _linear(texture: Texture, img: np.ndarray, uv) -> np.ndarray:
    uv = np.asarray(uv, dtype=np.float64)
    h, w = img.shape[:2]
    (ix, fx), (iy, fy) = _taps(uv[..., 0], w, texture.wrap_u), _taps(uv[..., 1], h, texture.wrap_v)
    fx, fy = fx[..., None], fy[..., None]
    low = img[iy[0], ix[0]] * (1 - fx) + img[iy[0], ix[1]] * fx
    high = img[iy[1], ix[0]] * (1 - fx) + img[iy[1], ix[1]] * fx
    return low * (1 - fy) + high * fy


def _taps(coord: np.ndarray, size: int, wrap: str) -> tuple[np.ndarray, np.ndarray]:
    """The two texel indices along one axis and the weight of the second."""
    x = np.nan_to_num(coord, nan=0.0, posinf=0.0, neginf=0.0) * size - 0.5
    i0 = np.floor(x)
    frac = x - i0
    idx = np.stack([i0, i0 + 1]).astype(np.int64)
    if wrap == "repeat":
        idx = np.mod(idx, size)
    elif wrap == "mirror":  # MIRRORED_REPEAT: every other copy reversed
        idx = np.mod(idx, 2 * size)
        idx = np.where(idx < size, idx, 2 * size - 1 - idx)
    else:
        idx = np.clip(idx, 0, size - 1)
    return idx, frac
