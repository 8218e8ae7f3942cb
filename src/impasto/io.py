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
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import png  # pypng: the one light writer of 16-bit RGB(A) PNG
from PIL import Image, UnidentifiedImageError

from .errors import InputError
from .outputs import Outputs, write_file
from .validate import check_finite_array

# Pillow imports its common format plugins on the first save, wherever that happens. The encoders here run
# on worker threads (a painting folder's files, an export's textures): two of them importing at once while
# a Ctrl-C lands in the main thread's own import can leave an import lock held, and the command hangs
# instead of stopping. So the plugins are imported now, once, and an encoder imports nothing.
Image.preinit()

__all__ = [
    "read_painting",
    "read_height",
    "as_painting",
    "as_height",
    "resolve_inputs",
    "read_data_file",
    "input_paths",
    "write_png",
    "write_height_png",
    "write_image",
    "png_bytes",
    "image_bytes",
    "height_png_bytes",
    "IMAGE_SUFFIXES",
    "MAX_PIXELS",
]

#: The largest image impasto reads, in pixels (Pillow's own bomb check is set to the same).
MAX_PIXELS = 64_000_000

PathLike = str | os.PathLike


@dataclass(frozen=True)
class Inputs:
    """The painting and heightfield a render starts from, with where they came from."""

    painting: np.ndarray
    height: np.ndarray
    painting_name: str
    height_name: str
    height_scale: float | None = None  # from a painting folder's params.json, if it gives one
    height_scale_source: str | None = None  # that params.json
    warnings: tuple[str, ...] = ()  # likely mistakes that are not errors: swapped files, another aspect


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


def as_painting(array, name: str = "painting") -> np.ndarray:
    """Return a painting as ``uint8 (H, W, 3)`` sRGB.

    Parameters
    ----------
    array : array_like of shape (H, W), (H, W, 3) or (H, W, 4)
        ``uint8`` or ``uint16`` (scaled to 8 bits) or float in [0, 1]. Grey is repeated into three
        channels; an alpha channel is composited over white.
    """
    arr = np.asarray(array)
    check_finite_array(name, arr, ndim=(2, 3), what="an image of shape (H, W), (H, W, 3) or (H, W, 4)")
    if arr.ndim == 3 and arr.shape[2] not in (1, 2, 3, 4):
        raise InputError(f"{name} must have 1, 3 or 4 channels; got shape {arr.shape}")
    if arr.dtype == np.uint8 and arr.ndim == 3 and arr.shape[2] == 3:
        return np.ascontiguousarray(arr)  # already what the renderer takes: no conversion
    if arr.dtype == np.uint8:
        f = arr.astype(np.float32) / 255.0
    elif arr.dtype == np.uint16:
        f = arr.astype(np.float32) / 65535.0
    elif np.issubdtype(arr.dtype, np.floating):
        f = arr.astype(np.float32)
        if f.min() < 0.0 or f.max() > 1.0:
            raise InputError(f"{name} as floats must lie in [0, 1]; got values from {f.min():g} to {f.max():g}")
    elif arr.dtype == np.bool_:
        f = arr.astype(np.float32)
    else:
        raise InputError(f"{name} must be uint8, uint16 or float; got dtype {arr.dtype}")
    if f.ndim == 2:
        f = f[:, :, None]
    if f.shape[2] in (2, 4):  # grey+alpha or RGBA: composite over white
        alpha = f[:, :, -1:]
        f = f[:, :, :-1] * alpha + (1.0 - alpha)
    if f.shape[2] == 1:
        f = np.repeat(f, 3, axis=2)
    return np.ascontiguousarray(np.clip(np.rint(f * 255.0), 0, 255).astype(np.uint8))


def as_height(array, name: str = "height") -> np.ndarray:
    """Return a heightfield as ``float32 (H, W)``.

    Parameters
    ----------
    array : array_like of shape (H, W)
        ``uint8`` (divided by 255), ``uint16`` (divided by 65535) or float (as given, must be finite).
        An array of shape (H, W, C) is accepted only when its channels are equal (a grey image saved
        as RGB); a heightfield is one channel.
    """
    arr = np.asarray(array)
    check_finite_array(name, arr, ndim=(2, 3), what="a 2-D array of shape (H, W)")
    if arr.ndim == 3:
        channels = arr[:, :, : min(arr.shape[2], 3)]
        if not (channels == channels[:, :, :1]).all():
            raise InputError(
                f"{name} must be a 2-D array of shape (H, W) (one channel); got shape {arr.shape} "
                "with channels that differ"
            )
        arr = channels[:, :, 0]
    if arr.dtype == np.uint8:
        out = arr.astype(np.float32) / 255.0
    elif arr.dtype == np.uint16:
        out = arr.astype(np.float32) / 65535.0
    elif np.issubdtype(arr.dtype, np.floating) or arr.dtype == np.bool_:
        out = arr.astype(np.float32, copy=False)  # a float32 heightfield passes through uncopied
    else:
        raise InputError(f"{name} must be uint8, uint16 or float; got dtype {arr.dtype}")
    return np.ascontiguousarray(out)


def read_painting(path: PathLike, role: str = "painting") -> np.ndarray:
    """Read a painting or photo file (PNG, JPEG, TIFF, ...) as ``uint8 (H, W, 3)`` sRGB.

    A camera's EXIF orientation is applied, so the image is the way up its viewer shows it. ``role``
    names the file in error messages ("painting", "photo").
    """
    return _read_painting(Path(path), role)[0]


def _read_painting(path: Path, role: str) -> tuple[np.ndarray, str]:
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


def resolve_inputs(painting, height=None) -> Inputs:
    """Turn the user's painting/height arguments into arrays.

    ``painting`` and ``height`` may be paths or arrays; when ``painting`` is a folder written by
    ``impasto paint`` and ``height`` is None, its ``painting.png`` and ``height.png`` are used. The
    height scale a painting folder's ``params.json`` records is returned with them, also when its
    ``height.png`` is given as a file.
    """
    from .folder import folder_inputs, recorded_height_scale

    is_path = isinstance(painting, (str, os.PathLike))
    if height is None:
        if is_path and Path(painting).is_dir():
            painting, height = folder_inputs(painting)
        elif is_path and not Path(painting).exists():
            raise InputError(f"painting file or folder {str(painting)!r} does not exist")
        else:
            hint = ""
            if is_path and (Path(painting).parent / "height.png").is_file():
                hint = f" (its folder {str(Path(painting).parent)!r} has a height.png: give the folder instead)"
            raise InputError("a heightfield is needed: give PAINTING HEIGHT, or a folder written by 'impasto paint'" + hint)
    mode = None
    if isinstance(painting, (str, os.PathLike)):
        (p_arr, mode), p_name = _read_painting(Path(painting), "painting"), str(painting)
    else:
        p_arr, p_name = as_painting(painting), "painting array"
    if isinstance(height, (str, os.PathLike)):
        try:
            h_arr, h_name = read_height(height), str(height)
        except InputError as exc:
            if mode in _HEIGHT_MODES:  # a colour image refused as heights, after a grey one taken as the painting
                raise InputError(f"{exc}; the painting {str(painting)!r} looks like a heightfield ({mode}): "
                                 "are PAINTING and HEIGHT swapped?") from None
            raise
    else:
        h_arr, h_name = as_height(height), "height array"
    scale, source = recorded_height_scale(height)
    return Inputs(p_arr, h_arr, p_name, h_name, scale, source, _likely_mistakes(painting, mode, p_arr, h_arr))


#: Pillow modes of 16-bit and float images: what heightfields are, and paintings are not.
_HEIGHT_MODES = ("I;16", "I;16B", "I;16L", "I", "F")


def _likely_mistakes(painting, mode: str | None, p_arr: np.ndarray, h_arr: np.ndarray) -> tuple[str, ...]:
    """Warnings for inputs that are probably not what the user meant: a painting file that looks like a
    heightfield (16-bit or float, or named so), and a heightfield of another aspect than the painting."""
    notes = []
    if isinstance(painting, (str, os.PathLike)):
        path = Path(painting)
        named = path.stem.lower() in ("height", "heightfield", "heights")
        if mode in _HEIGHT_MODES or named:
            notes.append(f"the painting {str(path)!r} looks like a heightfield ({mode}{', named ' + path.name if named else ''}): "
                         "are PAINTING and HEIGHT swapped?")
    (ph, pw), (hh, hw) = p_arr.shape[:2], h_arr.shape
    if abs((pw / ph) / (hw / hh) - 1.0) > 0.01 and abs(round(hw * ph / hh) - pw) > 1:
        notes.append(f"the heightfield is {hw}x{hh} and the painting {pw}x{ph}: their aspects differ "
                     f"({hw / hh:.3g} vs {pw / ph:.3g}), so the relief is stretched to the painting")
    return tuple(notes)


#: The largest settings or params file impasto reads, in bytes.
MAX_DATA_FILE = 16_000_000


def read_data_file(path: PathLike, what: str) -> dict:
    """A JSON or TOML (by suffix) file holding one object, read with every failure named: missing,
    not a regular file, unreadable, too large, not UTF-8, invalid, nested too deeply."""
    path = Path(path)
    kind = "TOML" if path.suffix.lower() == ".toml" else "JSON"
    _check_readable(path, what)
    try:
        if path.stat().st_size > MAX_DATA_FILE:
            raise InputError(f"{what} {str(path)!r} is larger than {MAX_DATA_FILE:,} bytes; a {kind} file of settings is small")
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"{what} {str(path)!r} cannot be read: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise InputError(f"{what} {str(path)!r} is not UTF-8 text: {exc}") from None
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


def input_paths(painting, height=None) -> dict[str, list[Path]]:
    """The files a command reads for ``painting``/``height`` (paths, arrays or a painting folder), by
    role, for :class:`impasto.outputs.Outputs` to refuse an output that would overwrite one."""
    roles: dict[str, list[Path]] = {}
    if isinstance(painting, (str, os.PathLike)):
        p = Path(painting)
        if height is None and p.is_dir():
            from .folder import PARAMS_FILE

            roles["painting"] = [p / "painting.png"]
            roles["heightfield"] = [p / "height.png"]
            roles["painting's params"] = [p / PARAMS_FILE]
        else:
            roles["painting"] = [p]
    if isinstance(height, (str, os.PathLike)):
        roles["heightfield"] = [Path(height)]
    return roles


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


def height_png_bytes(height: np.ndarray, name: str = "heights") -> bytes:
    """A heightfield in [0, 1] as a 16-bit grey PNG (h * 65535, rounded).

    Values outside [0, 1] are refused rather than clipped: a float heightfield of another range
    belongs in a ``.npy`` or float TIFF file.
    """
    h = as_height(height)
    lo, hi = float(h.min()), float(h.max())
    if lo < 0.0 or hi > 1.0:
        raise InputError(f"{name} must lie in [0, 1] for a 16-bit PNG; got {lo:g} to {hi:g}")
    return png_bytes(np.rint(h.astype(np.float64) * 65535.0).astype(np.uint16), name)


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
