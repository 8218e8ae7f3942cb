"""Reading paintings and heightfields, and writing images atomically.

Conventions (see DESIGN.md):

- A *painting* (the decal) is sRGB, returned as ``uint8`` of shape ``(H, W, 3)``; row 0 is the top.
- A *heightfield* is one channel, returned as ``float32`` of shape ``(H, W)`` in [0, 1] for integer
  files (8-bit / 255, 16-bit / 65535) and as given for float files (TIFF mode ``F``, ``.npy``). 16-bit
  and float data keep their full precision: nothing here goes through an 8-bit path.
- Every write goes to a temporary file beside the target and is renamed over it when complete, so a
  failure never leaves a half-written file.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import numpy as np
from PIL import Image, UnidentifiedImageError

from .errors import InputError
from .validate import check_finite_array, check_number

__all__ = [
    "read_painting",
    "read_height",
    "as_painting",
    "as_height",
    "resolve_inputs",
    "read_folder_params",
    "folder_height_scale",
    "write_png",
    "write_height_png",
    "write_image",
    "check_output_path",
    "atomic_path",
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


def _open_image(path: Path, role: str) -> Image.Image:
    if not path.exists():
        raise InputError(f"{role} file {str(path)!r} does not exist")
    if path.is_dir():
        raise InputError(f"{role} {str(path)!r} is a folder; expected an image file")
    old = Image.MAX_IMAGE_PIXELS
    Image.MAX_IMAGE_PIXELS = MAX_PIXELS
    try:
        img = Image.open(path)
        img.load()
    except Image.DecompressionBombError:
        raise InputError(
            f"{role} file {str(path)!r} is larger than impasto's limit of {MAX_PIXELS:,} pixels"
        ) from None
    except UnidentifiedImageError:
        raise InputError(f"{role} file {str(path)!r} is not an image impasto can read (PNG, JPEG, TIFF, ...)") from None
    except OSError as exc:
        raise InputError(f"{role} file {str(path)!r} could not be read: {exc}") from None
    finally:
        Image.MAX_IMAGE_PIXELS = old
    if img.width == 0 or img.height == 0:
        raise InputError(f"{role} file {str(path)!r} is an empty image ({img.width}x{img.height})")
    if img.width * img.height > MAX_PIXELS:
        raise InputError(f"{role} file {str(path)!r} is larger than impasto's limit of {MAX_PIXELS:,} pixels")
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
    from PIL import ImageOps

    path = Path(path)
    img = ImageOps.exif_transpose(_open_image(path, role))
    return as_painting(_image_to_array(img), name=f"{role} file {str(path)!r}")


def read_height(path: PathLike) -> np.ndarray:
    """Read a heightfield file as ``float32 (H, W)``.

    8-bit and 16-bit grey PNG/TIFF, float TIFF (mode ``F``) and NumPy ``.npy`` files are read at full
    precision; an RGB file is accepted when its channels are equal.
    """
    path = Path(path)
    name = f"heightfield file {str(path)!r}"
    if path.suffix.lower() == ".npy":
        if not path.exists():
            raise InputError(f"heightfield file {str(path)!r} does not exist")
        try:
            arr = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as exc:
            raise InputError(f"{name} is not a readable .npy array: {exc}") from None
        return as_height(arr, name=name)
    img = _open_image(path, "heightfield")
    return as_height(_image_to_array(img), name=name)


def resolve_inputs(painting, height=None) -> Inputs:
    """Turn the user's painting/height arguments into arrays.

    ``painting`` and ``height`` may be paths or arrays; when ``painting`` is a folder written by
    ``impasto paint`` and ``height`` is None, its ``painting.png`` and ``height.png`` are used.
    """
    if height is None:
        if isinstance(painting, (str, os.PathLike)) and Path(painting).is_dir():
            folder = Path(painting)
            p, h = folder / "painting.png", folder / "height.png"
            missing = [str(x.name) for x in (p, h) if not x.exists()]
            if missing:
                raise InputError(
                    f"folder {str(folder)!r} is not an impasto painting folder: it lacks {', '.join(missing)}"
                )
            painting, height = p, h
            return Inputs(read_painting(p), read_height(h), str(p), str(h), folder_height_scale(folder))
        elif isinstance(painting, (str, os.PathLike)) and not Path(painting).exists():
            raise InputError(f"painting file or folder {str(painting)!r} does not exist")
        else:
            hint = ""
            if isinstance(painting, (str, os.PathLike)) and (Path(painting).parent / "height.png").is_file():
                hint = f" (its folder {str(Path(painting).parent)!r} has a height.png: give the folder instead)"
            raise InputError("a heightfield is needed: give PAINTING HEIGHT, or a folder written by 'impasto paint'" + hint)
    if isinstance(painting, (str, os.PathLike)):
        p_arr, p_name = read_painting(painting), str(painting)
    else:
        p_arr, p_name = as_painting(painting), "painting array"
    if isinstance(height, (str, os.PathLike)):
        h_arr, h_name = read_height(height), str(height)
    else:
        h_arr, h_name = as_height(height), "height array"
    return Inputs(p_arr, h_arr, p_name, h_name)


def read_folder_params(folder: PathLike) -> dict | None:
    """The ``params.json`` of a painting folder written by ``impasto paint``, or None if it has none."""
    path = Path(folder) / "params.json"
    if not path.exists():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"painting folder file {str(path)!r} is not valid JSON: {exc}") from None
    if not isinstance(data, dict):
        raise InputError(f"painting folder file {str(path)!r} must hold a JSON object; got {type(data).__name__}")
    return data


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def folder_height_scale(folder: PathLike) -> float | None:
    """The height scale a painting folder's ``params.json`` records (what it was painted with), or None."""
    params = read_folder_params(folder)
    scale = params.get("height_scale") if params else None
    if scale is None:
        return None
    return check_number(f"height_scale in {str(Path(folder) / 'params.json')!r}", scale, minimum=0)


@contextlib.contextmanager
def atomic_path(path: PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it over ``path`` only if the block succeeds."""
    path = Path(path)
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.exists():
        raise InputError(f"output folder {str(parent)!r} does not exist")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.chmod(tmp_path, 0o666 & ~_umask())  # mkstemp makes the file private; the output is an ordinary file
        os.replace(tmp_path, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp_path.unlink()
        raise


def write_png(path: PathLike, array: np.ndarray) -> Path:
    """Write ``uint8`` or ``uint16`` data of shape (H, W), (H, W, 3) or (H, W, 4) as PNG, atomically.

    16-bit grey goes through Pillow; 16-bit colour (which Pillow cannot write) through pypng.
    """
    path = Path(path)
    arr = np.ascontiguousarray(array)
    if arr.dtype not in (np.uint8, np.uint16):
        raise InputError(f"image for {str(path)!r} must be uint8 or uint16; got {arr.dtype}")
    with atomic_path(path) as tmp:
        if arr.dtype == np.uint16 and arr.ndim == 3:
            import png  # pypng: the one light writer of 16-bit RGB(A) PNG

            h, w, c = arr.shape
            writer = png.Writer(width=w, height=h, bitdepth=16, greyscale=False, alpha=(c == 4))
            with open(tmp, "wb") as f:
                writer.write_array(f, arr.reshape(-1))
        else:
            Image.fromarray(arr).save(tmp, format="PNG")
    return path


_IMAGE_FORMATS = {".png": "PNG", ".jpg": "JPEG", ".jpeg": "JPEG", ".tif": "TIFF", ".tiff": "TIFF", ".bmp": "BMP"}


def check_output_path(path: PathLike, kinds=tuple(_IMAGE_FORMATS)) -> Path:
    """Check, before any work, that ``path`` has a known image suffix and its folder exists."""
    path = Path(path)
    if path.suffix.lower() not in kinds:
        raise InputError(f"output {str(path)!r} must end in one of {', '.join(kinds)}; got {path.suffix or 'no suffix'!r}")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(f"output folder {str(parent)!r} does not exist")
    if path.is_dir():
        raise InputError(f"output {str(path)!r} is a folder; expected a file name")
    return path


def write_image(path: PathLike, rgb: np.ndarray) -> Path:
    """Write an 8-bit sRGB image ``uint8 (H, W, 3)`` as PNG, JPEG, TIFF or BMP (by suffix), atomically."""
    path = check_output_path(path)
    arr = np.ascontiguousarray(rgb)
    if arr.dtype != np.uint8:
        raise InputError(f"image for {str(path)!r} must be uint8; got {arr.dtype}")
    if path.suffix.lower() == ".png":
        return write_png(path, arr)
    with atomic_path(path) as tmp:
        Image.fromarray(arr).save(tmp, format=_IMAGE_FORMATS[path.suffix.lower()], **({"quality": 95} if path.suffix.lower() in (".jpg", ".jpeg") else {}))
    return path


def write_height_png(path: PathLike, height: np.ndarray) -> Path:
    """Write a heightfield in [0, 1] as a 16-bit grey PNG (h * 65535, rounded), atomically.

    Values outside [0, 1] are refused rather than clipped: a float heightfield of another range
    belongs in a ``.npy`` or float TIFF file.
    """
    h = as_height(height)
    lo, hi = float(h.min()), float(h.max())
    if lo < 0.0 or hi > 1.0:
        raise InputError(f"heights for {str(path)!r} must lie in [0, 1] for a 16-bit PNG; got {lo:g} to {hi:g}")
    return write_png(path, np.rint(h.astype(np.float64) * 65535.0).astype(np.uint16))
