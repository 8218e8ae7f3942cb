"""Reading paintings and heightfields, and writing images atomically.

Conventions (see docs/DESIGN.md):

- A *painting* (the decal) is sRGB, returned as ``uint8`` of shape ``(H, W, 3)``; row 0 is the top.
- A *heightfield* is one channel, returned as ``float32`` of shape ``(H, W)`` in [0, 1] for integer
  files (8-bit / 255, 16-bit / 65535) and as given for float files (TIFF mode ``F``, ``.npy``). 16-bit
  and float data keep their full precision: nothing here goes through an 8-bit path.
- Every write goes to a temporary file beside the target and is renamed over it when complete, so a
  failure never leaves a half-written file.
"""

from __future__ import annotations

import io
import json
import os
import struct
import warnings
from pathlib import Path

import numpy as np
import png  # pypng: the one light writer of 16-bit RGB(A) PNG
from PIL import Image, UnidentifiedImageError

from .errors import InputError
from .outputs import Outputs, write_file
from .validate import as_height, as_painting

# Pillow imports its common format plugins on the first save, wherever that happens. The encoders here run
# on worker threads (a painting folder's files, an export's textures): two of them importing at once while
# a Ctrl-C lands in the main thread's own import can leave an import lock held, and the command hangs
# instead of stopping. So the plugins are imported now, once, and an encoder imports nothing.
Image.preinit()

__all__ = [
    "read_painting",
    "read_height",
    "read_painting_mode",
    "read_data_file",
    "read_text_file",
    "write_png",
    "write_height_png",
    "write_image",
    "png_bytes",
    "image_bytes",
    "height_png_bytes",
    "height_16bit",
    "scaled_down",
    "decimal_strings",
    "IMAGE_SUFFIXES",
    "MAX_PIXELS",
]

#: The largest image impasto reads, in pixels (Pillow's own bomb check is set to the same).
MAX_PIXELS = 64_000_000

PathLike = str | os.PathLike


def _check_readable(path: Path, what: str) -> None:
    """Refuse, by name, a missing file, a folder, or what is not a regular file (a pipe would block the
    read forever). ``what`` names the file in the message ("painting file", "settings file")."""
    if not path.exists():
        raise InputError(f"{what} {str(path)!r} does not exist")
    if path.is_dir():
        raise InputError(f"{what} {str(path)!r} is a folder; expected a file")
    if not path.is_file():
        raise InputError(f"{what} {str(path)!r} is not a regular file (a pipe, device or socket)")


def _read_error(exc: BaseException, path: Path, role: str) -> BaseException:
    """The error to raise for ``exc`` met while decoding an image: impasto's own, naming the file."""
    if isinstance(exc, InputError) or not isinstance(exc, Exception):
        return exc  # ours already, or Ctrl-C
    if isinstance(exc, Image.DecompressionBombError):
        return InputError(f"{role} file {str(path)!r} is larger than impasto's limit of {MAX_PIXELS:,} pixels")
    if isinstance(exc, UnidentifiedImageError):
        return InputError(f"{role} file {str(path)!r} is not an image impasto can read (PNG, JPEG, TIFF, ...)")
    if isinstance(exc, OSError):
        return InputError(f"{role} file {str(path)!r} could not be read: {exc.strerror or exc}")
    if isinstance(exc, (ValueError, SyntaxError, EOFError, IndexError, TypeError, KeyError, MemoryError, struct.error)):
        # Pillow's decoders raise these on corrupt or hostile data (e.g. a text chunk too large)
        return InputError(f"{role} file {str(path)!r} is corrupt or not a supported image: {exc}")
    return exc


def _open_image(path: Path, role: str) -> Image.Image:
    """Open and decode an image, refusing (by its header, before decoding) one over :data:`MAX_PIXELS`.

    Pillow's process-wide ``MAX_IMAGE_PIXELS`` is left as it is; impasto's own limit is checked here.
    """
    _check_readable(path, f"{role} file")
    img = None
    try:
        with warnings.catch_warnings():  # Pillow warns of sizes past its own limit, above impasto's: refused just below
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            img = Image.open(path)
        if img.width * img.height > MAX_PIXELS:
            raise InputError(f"{role} file {str(path)!r} is {img.width}x{img.height}, larger than impasto's limit "
                             f"of {MAX_PIXELS:,} pixels")
        img.load()
    except BaseException as exc:
        if img is not None:
            img.close()
        raise _read_error(exc, path, role) from None
    if img.width == 0 or img.height == 0:
        raise InputError(f"{role} file {str(path)!r} is an empty image ({img.width}x{img.height})")
    return img


def _image_to_array(img: Image.Image) -> np.ndarray:
    """Pixel data as an array without any lossy conversion (16-bit stays 16-bit)."""
    if img.mode in ("I;16", "I;16B", "I;16L"):
        return np.asarray(img).astype(np.uint16)
    if img.mode == "I":
        arr = np.asarray(img)
        if arr.min() >= 0 and arr.max() <= 65535:
            return arr.astype(np.uint16)
        return arr.astype(np.float64) / float(2**32 - 1)
    if img.mode == "F":
        return np.asarray(img, dtype=np.float32)
    if img.mode in ("L", "RGB", "RGBA", "LA"):
        return np.asarray(img)
    if img.mode == "P" or img.mode == "PA":
        return np.asarray(img.convert("RGBA" if "transparency" in img.info else "RGB"))
    if img.mode == "1":
        return np.asarray(img.convert("L"))
    return np.asarray(img.convert("RGB"))


def read_painting(path: PathLike, role: str = "painting") -> np.ndarray:
    """Read a painting or photo file (PNG, JPEG, TIFF, ...) as ``uint8 (H, W, 3)`` sRGB.

    A camera's EXIF orientation is applied, so the image is the way up its viewer shows it. ``role``
    names the file in error messages ("painting", "photo").
    """
    return read_painting_mode(Path(path), role)[0]


def read_painting_mode(path: Path, role: str) -> tuple[np.ndarray, str]:
    """:func:`read_painting`'s array and the file's Pillow mode (a heightfield's is 16-bit or float)."""
    from PIL import ImageOps

    with _open_image(path, role) as img:  # closed here: a TIFF keeps its file open after loading
        mode = img.mode
        arr = _image_to_array(ImageOps.exif_transpose(img))
    return as_painting(arr, name=f"{role} file {str(path)!r}"), mode


def _load_npy(path: Path, name: str) -> np.ndarray:
    """A ``.npy`` array, its header checked (shape, dtype, size) before any data is read."""
    _check_readable(path, "heightfield file")
    try:
        with open(path, "rb") as f:  # the header first: a claimed size is refused before any memory is taken
            version = np.lib.format.read_magic(f)
            read = np.lib.format.read_array_header_1_0 if version == (1, 0) else np.lib.format.read_array_header_2_0
            shape, _, dtype = read(f)
        if int(np.prod(shape, dtype=np.float64)) > MAX_PIXELS:
            raise InputError(f"{name} holds an array of shape {shape}, larger than impasto's limit of {MAX_PIXELS:,} values")
        if dtype.hasobject:
            raise InputError(f"{name} holds Python objects; a heightfield is numbers")
        return np.array(np.load(path, mmap_mode="r", allow_pickle=False))  # maps the file: reads what is there
    except InputError:
        raise
    except Exception as exc:  # numpy's header parser raises many kinds (ValueError, EOFError, TokenError, ...)
        raise InputError(f"{name} is not a readable .npy array: {exc}") from None


def read_height(path: PathLike) -> np.ndarray:
    """Read a heightfield file as ``float32 (H, W)``.

    8-bit and 16-bit grey PNG/TIFF, float TIFF (mode ``F``) and NumPy ``.npy`` files are read at full
    precision; an RGB file is accepted when its channels are equal.
    """
    path = Path(path)
    name = f"heightfield file {str(path)!r}"
    if path.suffix.lower() == ".npy":
        return as_height(_load_npy(path, name), name=name)
    with _open_image(path, "heightfield") as img:
        arr = _image_to_array(img)
    return as_height(arr, name=name)


#: The largest settings or params file impasto reads, in bytes.
MAX_DATA_FILE = 16_000_000


def read_text_file(path: PathLike, what: str, limit: int = MAX_DATA_FILE, why: str = "") -> str:
    """The UTF-8 text of the file ``path``, with every failure named: missing, a folder, not a regular file
    (a pipe would block for ever), larger than ``limit`` bytes (``why`` says why that is the limit), unreadable,
    not UTF-8. ``what`` names the file in the messages ("settings file", "manifest")."""
    path = Path(path)
    _check_readable(path, what)
    try:
        if path.stat().st_size > limit:
            raise InputError(f"{what} {str(path)!r} is larger than {limit:,} bytes" + (f"; {why}" if why else ""))
        return path.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"{what} {str(path)!r} cannot be read: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise InputError(f"{what} {str(path)!r} is not UTF-8 text: {exc}") from None


def read_data_file(path: PathLike, what: str) -> dict:
    """A JSON or TOML (by suffix) file holding one object, read with every failure named: missing,
    not a regular file, unreadable, too large, not UTF-8, invalid, nested too deeply."""
    path = Path(path)
    kind = "TOML" if path.suffix.lower() == ".toml" else "JSON"
    text = read_text_file(path, what, MAX_DATA_FILE, f"a {kind} file of settings is small")
    try:
        if kind == "TOML":
            import tomllib

            data = tomllib.loads(text)
        else:
            data = json.loads(text)
    except RecursionError:
        raise InputError(f"{what} {str(path)!r} is nested too deeply to be {kind} settings") from None
    except ValueError as exc:  # JSONDecodeError and TOMLDecodeError are ValueErrors
        raise InputError(f"{what} {str(path)!r} is not valid {kind}: {exc}") from None
    if not isinstance(data, dict):
        raise InputError(f"{what} {str(path)!r} must hold a {kind} object of settings; got {type(data).__name__}")
    return data


def decimal_strings(values: np.ndarray, decimals: int) -> np.ndarray:
    """``repr(float(v))`` of every ``v`` of ``np.round(values, decimals)`` (what ``json.dumps`` writes for
    it), same shape, as an object array of str. Each rounded value is the float nearest ``k / 10**decimals``
    for a whole ``k``, whose shortest repr is that decimal without trailing zeros: its whole part and its
    decimals come from two small tables instead of one float repr each (the bulk of writing strokes.json)."""
    q = np.round(np.asarray(values, np.float64), decimals)
    scale = 10**decimals
    k = np.abs(np.rint(q * scale)).astype(np.int64)
    whole, frac = np.divmod(k, scale)
    wholes = np.array([str(i) for i in range(int(whole.max(initial=0)) + 1)], dtype=object)
    fracs = np.array(["." + (f"{f:0{decimals}d}".rstrip("0") or "0") for f in range(scale)], dtype=object)
    out = wholes[whole] + fracs[frac]
    negative = np.signbit(q)  # -0.0 keeps its sign, as repr does
    if negative.any():
        out[negative] = "-" + out[negative]
    return out


def png_bytes(array: np.ndarray, name: str = "image", compress_level: int = 6) -> bytes:
    """``uint8`` or ``uint16`` data of shape (H, W), (H, W, 3) or (H, W, 4) encoded as PNG (zlib level
    ``compress_level``).

    16-bit grey goes through Pillow; 16-bit colour (which Pillow cannot write) through pypng.
    """
    arr = np.ascontiguousarray(array)
    if arr.dtype not in (np.uint8, np.uint16):
        raise InputError(f"{name} must be uint8 or uint16 to be written as PNG; got {arr.dtype}")
    buf = io.BytesIO()
    if arr.dtype == np.uint16 and arr.ndim == 3:
        h, w, c = arr.shape
        png.Writer(width=w, height=h, bitdepth=16, greyscale=False, alpha=(c == 4),
                   compression=compress_level).write_array(buf, arr.reshape(-1))
    else:
        Image.fromarray(arr).save(buf, format="PNG", compress_level=compress_level)
    return buf.getvalue()


_IMAGE_FORMATS = {".png": "PNG", ".jpg": "JPEG", ".jpeg": "JPEG", ".tif": "TIFF", ".tiff": "TIFF", ".bmp": "BMP"}
IMAGE_SUFFIXES = tuple(_IMAGE_FORMATS)


def image_bytes(rgb: np.ndarray, suffix: str = ".png", name: str = "image") -> bytes:
    """An 8-bit sRGB image ``uint8 (H, W, 3)`` encoded as PNG, JPEG (quality 95), TIFF or BMP, by ``suffix``."""
    arr = np.ascontiguousarray(rgb)
    if arr.dtype != np.uint8:
        raise InputError(f"{name} must be uint8; got {arr.dtype}")
    suffix = suffix.lower()
    if suffix == ".png":
        return png_bytes(arr, name)
    buf = io.BytesIO()
    Image.fromarray(arr).save(buf, format=_IMAGE_FORMATS[suffix], **({"quality": 95} if suffix in (".jpg", ".jpeg") else {}))
    return buf.getvalue()


def scaled_down(image: np.ndarray, max_side: int) -> np.ndarray:
    """``image`` (H, W[, C]), uint8 sRGB or float32 data, with its longer side scaled down to ``max_side``
    (Lanczos for pictures, a box filter for float data such as heights); as it is when it already fits."""
    h, w = image.shape[:2]
    if max(h, w) <= max_side:
        return image
    k = max_side / max(h, w)
    size = (max(1, round(w * k)), max(1, round(h * k)))
    if image.dtype == np.uint8:
        return np.asarray(Image.fromarray(np.ascontiguousarray(image)).resize(size, Image.Resampling.LANCZOS))
    return np.asarray(Image.fromarray(np.asarray(image, np.float32), mode="F").resize(size, Image.Resampling.BOX))


def height_16bit(height: np.ndarray, name: str = "heights") -> np.ndarray:
    """A heightfield in [0, 1] as the 16-bit values a height PNG holds (h * 65535, rounded), uint16 (H, W);
    ``as_height`` of them is what :func:`read_height` reads back.

    Values outside [0, 1] are refused rather than clipped: a float heightfield of another range
    belongs in a ``.npy`` or float TIFF file.
    """
    h = as_height(height)
    lo, hi = float(h.min()), float(h.max())
    if lo < 0.0 or hi > 1.0:
        raise InputError(f"{name} must lie in [0, 1] for a 16-bit PNG; got {lo:g} to {hi:g}")
    return np.rint(h.astype(np.float64) * 65535.0).astype(np.uint16)


def height_png_bytes(height: np.ndarray, name: str = "heights") -> bytes:
    """A heightfield in [0, 1] as a 16-bit grey PNG (:func:`height_16bit`)."""
    return png_bytes(height_16bit(height, name), name)


def write_png(path: PathLike, array: np.ndarray) -> Path:
    """Write ``uint8``/``uint16`` data of shape (H, W), (H, W, 3) or (H, W, 4) as PNG, atomically."""
    return write_file(path, png_bytes(array, f"image for {str(path)!r}"))


def write_image(path: PathLike, rgb: np.ndarray) -> Path:
    """Write an 8-bit sRGB image ``uint8 (H, W, 3)`` as PNG, JPEG, TIFF or BMP (by suffix), atomically."""
    path = Path(path)
    with Outputs() as out:
        out.file(path, kinds=IMAGE_SUFFIXES)
        out.write(path, image_bytes(rgb, path.suffix, f"image for {str(path)!r}"))
    return path


def write_height_png(path: PathLike, height: np.ndarray) -> Path:
    """Write a heightfield in [0, 1] as a 16-bit grey PNG (h * 65535, rounded), atomically."""
    return write_file(path, height_png_bytes(height, f"heights for {str(path)!r}"))
