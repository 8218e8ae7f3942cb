import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from impasto import InputError, read_height, read_painting, write_png
from impasto.folder import resolve_inputs
from impasto.io import write_image


def test_16bit_png_round_trip_is_exact(tmp_path):
    h = np.random.default_rng(1).integers(0, 65536, (17, 23)).astype(np.uint16)
    write_png(tmp_path / "h.png", h)
    back = read_height(tmp_path / "h.png")
    np.testing.assert_array_equal(np.rint(back * 65535).astype(np.uint16), h)
    assert len(np.unique(back)) > 256  # not squeezed through 8 bits


def test_float_tiff_and_npy_keep_their_values(tmp_path):
    h = np.random.default_rng(2).random((9, 11)).astype(np.float32)
    Image.fromarray(h, mode="F").save(tmp_path / "h.tif")
    np.save(tmp_path / "h.npy", h)
    np.testing.assert_array_equal(read_height(tmp_path / "h.tif"), h)
    np.testing.assert_array_equal(read_height(tmp_path / "h.npy"), h)


def test_16bit_rgb_png_written_through_pypng(tmp_path):
    img = np.random.default_rng(3).integers(0, 65536, (5, 7, 3)).astype(np.uint16)
    write_png(tmp_path / "n.png", img)
    import png

    with open(tmp_path / "n.png", "rb") as f:
        w, h, rows, info = png.Reader(file=f).asDirect()
        pixels = np.vstack([np.asarray(r) for r in rows])
    assert info["bitdepth"] == 16
    np.testing.assert_array_equal(pixels.reshape(5, 7, 3), img)


def test_painting_modes(tmp_path):
    grey = np.full((4, 6), 77, np.uint8)
    Image.fromarray(grey).save(tmp_path / "g.png")
    assert read_painting(tmp_path / "g.png").shape == (4, 6, 3)
    rgba = np.zeros((4, 6, 4), np.uint8)
    Image.fromarray(rgba).save(tmp_path / "a.png")
    assert (read_painting(tmp_path / "a.png") == 255).all()  # transparent composites over white


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda p: None, "does not exist"),
        (lambda p: p.write_text("not an image"), "not an image"),
        (lambda p: np.save(p.with_suffix(".npy"), np.array([[np.nan, 0.0]])), "NaN"),
    ],
)
def test_bad_height_files(tmp_path, make, match):
    path = tmp_path / "h.png"
    make(path)
    target = path.with_suffix(".npy") if match == "NaN" else path
    with pytest.raises(InputError, match=match) as info:
        read_height(target)
    assert str(target) in str(info.value)  # the message names the file


def test_folder_without_height_is_refused(tmp_path):
    Image.fromarray(np.zeros((3, 3, 3), np.uint8)).save(tmp_path / "painting.png")
    with pytest.raises(InputError, match="lacks height.png"):
        resolve_inputs(tmp_path)


def test_failed_write_leaves_nothing(tmp_path):
    with pytest.raises(InputError):
        write_image(tmp_path / "x.png", np.zeros((3, 3, 3), np.float32))
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(InputError, match="uint8"):  # a folder made for the output goes again on failure
        write_image(tmp_path / "missing" / "x.png", np.zeros((3, 3, 3), np.float32))
    assert list(tmp_path.iterdir()) == []
    write_image(tmp_path / "made" / "x.png", np.zeros((3, 3, 3), np.uint8))  # missing folders are made
    assert [p.name for p in tmp_path.rglob("*")] == ["made", "x.png"]


def test_height_png_writer_refuses_out_of_range(tmp_path):
    from impasto.io import write_height_png

    with pytest.raises(InputError, match=r"\[0, 1\]"):
        write_height_png(tmp_path / "h.png", np.array([[0.0, 1.5]]))
    assert list(tmp_path.iterdir()) == []
    write_height_png(tmp_path / "h.png", np.array([[0.0, 0.5, 1.0]]))
    np.testing.assert_array_equal(np.asarray(Image.open(tmp_path / "h.png")), [[0, 32768, 65535]])


def test_photo_exif_orientation_is_applied(tmp_path):
    a = np.zeros((20, 40, 3), np.uint8)
    a[:, :10] = 255  # white on the left as stored
    im = Image.fromarray(a)
    exif = im.getexif()
    exif[0x0112] = 6  # "rotate 90 degrees clockwise to display"
    im.save(tmp_path / "phone.jpg", exif=exif.tobytes(), quality=95)
    shown = read_painting(tmp_path / "phone.jpg")
    assert shown.shape == (40, 20, 3)
    assert shown[:8].mean() > 240 and shown[-8:].mean() < 15  # the left edge is now at the top


def test_a_painting_without_its_heightfield_points_at_its_folder(tmp_path):
    Image.fromarray(np.zeros((4, 4, 3), np.uint8)).save(tmp_path / "painting.png")
    with pytest.raises(InputError, match="a heightfield is needed") as exc:
        resolve_inputs(tmp_path / "painting.png")
    assert "height.png" not in str(exc.value)
    Image.fromarray(np.zeros((4, 4), np.uint8)).save(tmp_path / "height.png")
    with pytest.raises(InputError, match="has a height.png: give the folder instead"):
        resolve_inputs(tmp_path / "painting.png")


def test_the_encoders_that_run_on_worker_threads_import_nothing():
    # a painting folder's files and an export's textures are encoded on worker threads: an import there
    # (Pillow's plugins on first save, pypng) can deadlock on the import lock when a Ctrl-C lands in the
    # main thread's own import, and the command hangs instead of stopping
    code = """
import sys
import numpy as np
import impasto.io as io
from impasto.heightfield import encode_normal_map, normals
before = set(sys.modules)
h = np.linspace(0, 1, 12 * 16, dtype=np.float32).reshape(12, 16)
io.png_bytes(np.zeros((12, 16, 3), np.uint8)), io.png_bytes(np.zeros((12, 16, 4), np.uint16)), io.height_png_bytes(h)
io.png_bytes(encode_normal_map(normals(h, 0.05, "central"), "opengl", 8), compress_level=4)
print(sorted(set(sys.modules) - before))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_scaled_down_keeps_what_fits_and_shrinks_the_longer_side():
    from impasto.io import scaled_down

    rgb = np.random.default_rng(0).integers(0, 256, (30, 90, 3)).astype(np.uint8)
    assert scaled_down(rgb, 90) is rgb
    small = scaled_down(rgb, 45)
    assert small.shape == (15, 45, 3) and small.dtype == np.uint8
    h = np.random.default_rng(1).random((40, 20)).astype(np.float32)
    box = scaled_down(h, 10)  # float data by box means: each value the mean of its 4x4 block
    assert box.shape == (10, 5) and np.allclose(box, h.reshape(10, 4, 5, 4).mean(axis=(1, 3)), atol=1e-5)


def test_a_large_paintings_preview_is_at_most_the_preview_side(gl):
    from impasto.render import PREVIEW_MAX_SIDE, preview_image

    w = PREVIEW_MAX_SIDE + 500
    img = preview_image(np.full((60, w, 3), 128, np.uint8), np.zeros((60, w), np.float32), 0.05)
    assert img.shape == (round(60 * PREVIEW_MAX_SIDE / w), PREVIEW_MAX_SIDE, 3)
