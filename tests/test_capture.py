"""Photometric stereo in a closed loop with impasto's own renderer, light from a sphere's highlight, the
capture command's folder, and bad captures."""

import re

import numpy as np
import pytest
from helpers.references import srgb_encode
from PIL import Image

from impasto import Light, Material, RenderSettings
from impasto.capture import (
    capture,
    capture_inputs,
    find_sphere,
    integrate_normals,
    linear_light,
    linear_luminance,
    read_lp,
    sphere_lights,
    write_lp,
)
from impasto.cli import main
from impasto.errors import InputError
from impasto.heightfield import normals as np_normals


def _surface(rows=96, cols=128):
    y, x = np.mgrid[0:rows, 0:cols]
    h = 0.5 + 0.25 * np.sin(x / 7.0) * np.cos(y / 9.0) + 0.15 * np.sin((x + y) / 13.0)
    h = ((h - h.min()) / (h.max() - h.min())).astype(np.float32)
    painting = np.stack([60 + x, 90 + y, 200 - x // 2], axis=-1).astype(np.uint8)
    return painting, h


def _lights(n=16):
    """n directions round the painting, 15 to 60 degrees high."""
    return [Light.raking(360.0 * k / n, 15.0 + 45.0 * ((k * 7) % n) / (n - 1)) for k in range(n)]


def _photos(gl, painting, h, s, *, specular=0.0, shadows=False, n=16, lights=None):
    from impasto.gl import Renderer

    r = Renderer(painting, h)
    try:
        lights = _lights(n) if lights is None else lights
        material = Material(ambient=0.0, specular=(specular,) * 3)
        photos = [r.render(RenderSettings(mode="normal", height_scale=s, samples=1, shadows=shadows, occlusion=False,
                                          light=L, material=material)) for L in lights]
    finally:
        r.release()
    return photos, np.array([L.direction for L in lights])


def _errors(c, painting, h, s):
    inner = (slice(2, -2), slice(2, -2))
    ref = np_normals(h, s, "central")
    angle = np.degrees(np.arccos(np.clip((c.normals * ref).sum(-1), -1, 1)))[inner].mean()
    z = c.height_scale * (c.height - c.midlevel)
    corr = np.corrcoef(z.ravel(), (s * h).ravel())[0, 1]

    def srgb(a):
        return np.clip(srgb_encode(np.clip(a, 0, 1)) * 255, 0, 255)

    albedo = np.abs(srgb(c.albedo) - srgb(linear_light(painting)))[inner].mean()
    return angle, corr, albedo


@pytest.mark.parametrize("specular, shadows, scale, max_angle", [(0.0, False, 0.05, 2.0), (0.25, False, 0.05, 4.0),
                                                                  (0.25, True, 0.15, 5.0)],
                         ids=["lambertian", "default-specular", "shadows"])
def test_a_rendered_capture_gives_back_the_normals_heights_and_colours(gl, specular, shadows, scale, max_angle):
    painting, h = _surface()
    photos, lights = _photos(gl, painting, h, scale, specular=specular, shadows=shadows)
    c = capture(photos, lights, keep_low_frequencies=True)  # the surface's relief is as wide as the image
    angle, corr, albedo = _errors(c, painting, h, scale)
    assert angle <= max_angle and corr >= 0.98, (angle, corr)
    assert albedo <= 3.0  # with highlights too: the luminance albedo is a low share of Y / (n.l), not a fit
    if specular == 0:
        assert c.height_scale == pytest.approx(scale, rel=0.02)
    assert c.confidence.mean() > 0.9 and c.residuals.shape == (16,)


def test_coloured_paint_is_fitted_on_its_colour_which_highlights_leave_alone_and_grey_paint_on_luminance(gl):
    painting, h = _surface()
    photos, lights = _photos(gl, painting, h, 0.05, specular=0.25)
    on, off = capture(photos, lights), capture(photos, lights, dichromatic=False)
    ref = np_normals(h, 0.05, "central")
    inner = (slice(2, -2), slice(2, -2))
    assert on.colour_fitted > 0.95 and off.colour_fitted == 0.0
    e_on, e_off = _angles(on.normals, ref)[inner].mean(), _angles(off.normals, ref)[inner].mean()
    assert e_on <= 0.6 and e_off >= 2 * e_on, (e_on, e_off)
    # grey paint has no colour to fit: the luminance fit, to the bit
    grey = np.repeat(painting.mean(axis=2, keepdims=True).astype(np.uint8), 3, axis=2)
    photos, lights = _photos(gl, grey, h, 0.05, specular=0.25)
    on, off = capture(photos, lights), capture(photos, lights, dichromatic=False)
    assert on.colour_fitted == 0.0 and np.array_equal(on.normals, off.normals)


def test_a_few_spoilt_near_horizontal_normals_do_not_tilt_the_integrated_relief():
    # three pixels of 12,288 whose fit went wrong at a shadow's edge (normals 89.9 degrees from the camera)
    # carried slopes hundreds of times the paint's, and put the relief of the painted demo 100x too high
    _, h = _surface()
    s = 0.05
    n = np_normals(h, s, "central").copy()
    for r, c, (x, y) in [(20, 30, (1.0, 0.0)), (50, 90, (0.0, -1.0)), (70, 10, (0.7, 0.7))]:
        n[r, c] = np.array([x, y, 0.001]) / np.linalg.norm([x, y, 0.001])
    z = integrate_normals(n, keep_low_frequencies=True)
    assert np.ptp(z) == pytest.approx(s * np.ptp(h), rel=0.03)
    assert np.corrcoef(z.ravel(), h.ravel())[0, 1] >= 0.999


def test_the_painted_demo_lit_with_shadows_comes_back_as_it_was_painted(gl):
    # impasto's own painting of its bundled photo, in shadowed light: the case three spoilt pixels at
    # shadow edges once put 100 times too high (height correlation 0.39)
    import impasto
    from impasto.samples import demo_photo_path

    p = impasto.paint(np.asarray(Image.open(demo_photo_path()).convert("RGB")), seed=1)
    ref = np_normals(p.height, p.height_scale, "central")
    photos, lights = _photos(gl, p.painting, p.height, p.height_scale, shadows=True)
    c = capture(photos, lights, keep_low_frequencies=True)
    z = c.height_scale * (c.height - c.midlevel)
    assert np.corrcoef(z.ravel(), p.height.ravel())[0, 1] >= 0.99
    assert c.height_scale == pytest.approx(p.height_scale * np.ptp(p.height), rel=0.05)
    assert _angles(c.normals, ref)[2:-2, 2:-2].mean() <= 1.0
    # taken for a flat canvas (the default), the painter's own wide build-up of layers is lost, a little
    flat = capture(photos, lights)
    assert np.array_equal(flat.normals, c.normals)
    assert 0.97 <= np.corrcoef((flat.height_scale * flat.height).ravel(), p.height.ravel())[0, 1] < 0.99
    # the default specular too: its dark paint is seen mostly through white highlights, which the fit on
    # colour does not see (on luminance alone: 5.4 degrees on average, 17 where the paint is darkest)
    photos, lights = _photos(gl, p.painting, p.height, p.height_scale, specular=0.25, shadows=True)
    c = capture(photos, lights, keep_low_frequencies=True)
    z = c.height_scale * (c.height - c.midlevel)
    assert np.corrcoef(z.ravel(), p.height.ravel())[0, 1] >= 0.98 and c.colour_fitted > 0.9
    assert _angles(c.normals, ref)[2:-2, 2:-2].mean() <= 1.0
    assert _errors(c, p.painting, p.height, p.height_scale)[2] <= 3.0  # albedo, levels of 255 (10.5 on luminance)


def _sphere_image(direction, size=96, radius=40.0):
    """A shiny sphere seen orthographically, lit by ``direction``: Lambert plus a sharp Blinn-Phong highlight."""
    y, x = np.mgrid[0:size, 0:size]
    nx, ny = (x + 0.5 - size / 2) / radius, -(y + 0.5 - size / 2) / radius
    inside = nx * nx + ny * ny < 1
    nz = np.sqrt(np.clip(1 - nx * nx - ny * ny, 0, 1))
    n = np.stack([nx, ny, nz], -1)
    half = np.asarray(direction) + np.array([0.0, 0.0, 1.0])
    half /= np.linalg.norm(half)
    value = 0.3 * np.clip(n @ direction, 0, 1) + np.clip(n @ half, 0, 1) ** 400
    img = np.where(inside, np.clip(value, 0, 1), 0.0)
    return (img * 255).astype(np.uint8)


def test_lights_from_a_spheres_highlight_are_within_two_degrees():
    true = np.array([L.direction for L in _lights(12)])
    images = [_sphere_image(d) for d in true]
    found = sphere_lights(images, (48.0, 48.0, 40.0))
    angles = np.degrees(np.arccos(np.clip((found * true).sum(1), -1, 1)))
    assert angles.max() <= 2.0, angles
    # capture hands it the linear luminance it has already decoded: the same lights
    assert np.allclose(sphere_lights([linear_luminance(i) for i in images], (48.0, 48.0, 40.0)), found, atol=1e-6)


def _with_sphere(photos, lights, centre, radius, ground=None):
    """The photos with a shiny sphere (:func:`_sphere_image`, lit by each photo's light) of ``radius``
    pixels at ``centre`` (x, y): over the painting, or on a panel of grey ``ground`` (0-255) beside it."""
    out = []
    size = int(2 * radius + 8)
    y, x = np.mgrid[0:size, 0:size]
    disc = (x + 0.5 - size / 2) ** 2 + (y + 0.5 - size / 2) ** 2 < radius * radius
    for img, d in zip(photos, lights):
        sphere = np.repeat(_sphere_image(d, size=size, radius=radius)[..., None], 3, axis=2)
        if ground is not None:
            img = np.concatenate([img, np.full((img.shape[0], size, 3), ground, np.uint8)], axis=1)
        img = img.copy()
        x0, y0 = int(centre[0] - size / 2), int(centre[1] - size / 2)
        img[y0:y0 + size, x0:x0 + size][disc] = sphere[disc]
        out.append(img)
    return out


def _angles(a, b):
    return np.degrees(np.arccos(np.clip((a * b).sum(-1), -1, 1)))


@pytest.mark.parametrize("ground", [0, 60, 128, 230])
def test_a_shiny_sphere_beside_the_painting_is_found_and_gives_the_lights(gl, ground):
    painting, h = _surface()
    photos, lights = _photos(gl, painting, h, 0.05)
    shots = _with_sphere(photos, lights, (128 + 44, 48), 40.0, ground=ground)  # on a panel 88 pixels wide
    x, y, r = find_sphere(np.stack([linear_luminance(p) for p in shots]))
    assert abs(x - 172) < 0.3 and abs(y - 48) < 0.3 and abs(r - 40) < 0.6, (x, y, r)
    c = capture(shots)
    assert c.lights_from == "sphere found" and c.sphere == pytest.approx((x, y, r), abs=0.05)
    assert _angles(c.lights, lights).max() <= 2.0
    ref = np_normals(h, 0.05, "central")
    assert _angles(c.normals[2:-2, 2:126], ref[2:-2, 2:-2]).mean() <= 2.0


def test_a_sphere_over_a_glossy_shadowed_relief_is_found_and_none_where_there_is_none(gl):
    painting, h = _surface(192, 256)
    photos, lights = _photos(gl, painting, h, 0.15, specular=0.25, shadows=True)
    stack = np.stack([linear_luminance(p) for p in photos])
    assert find_sphere(stack) is None  # glints and cast shadows of the relief are no sphere
    with pytest.raises(InputError, match="no shiny sphere was found"):
        capture(photos)
    shots = _with_sphere(photos, lights, (214, 150), 32.0)
    x, y, r = find_sphere(np.stack([linear_luminance(p) for p in shots]))
    assert abs(x - 214) < 0.3 and abs(y - 150) < 0.3 and abs(r - 32) < 0.5, (x, y, r)
    assert _angles(sphere_lights(shots, (x, y, r)), lights).max() <= 2.0


def test_the_capture_command_writes_a_painting_folder_impasto_renders(gl, tmp_path, capsys):
    painting, h = _surface(48, 64)
    photos, lights = _photos(gl, painting, h, 0.05, n=12)
    names = []
    for k, img in enumerate(photos):
        Image.fromarray(img).save(tmp_path / f"p{k:02d}.png")
        names.append(f"p{k:02d}.png")
    write_lp(tmp_path / "lights.lp", names, lights)
    out = tmp_path / "captured"
    assert main(["capture", "-o", str(out), "--lights", str(tmp_path / "lights.lp"), "--lights-out",
                 str(tmp_path / "used.lp"), "--keep-low-frequencies"]) == 0  # the surface's relief is as wide as the image
    assert sorted(p.name for p in out.iterdir()) == sorted(["painting.png", "height.png", "normal.png", "params.json",
                                                            "capture.json", "confidence.png", "preview.png"])
    used_names, used = read_lp(tmp_path / "used.lp")
    assert [p.name for p in used_names] == names and np.allclose(used, lights, atol=1e-5)
    import json

    params = json.loads((out / "params.json").read_text())
    assert params["source"] == "capture" and params["height_scale"] == pytest.approx(0.05, rel=0.03)
    assert main(["render", str(out), "-o", str(tmp_path / "r.png")]) == 0
    assert "from " + str(out / "params.json") in capsys.readouterr().err  # the folder gives its height scale
    # Python writes the same folder: capture, then write_capture_folder
    from impasto.capture import write_capture_folder

    named, lp_lights = read_lp(tmp_path / "lights.lp")  # the lights as the command read them (6 decimals)
    c = capture(named, lp_lights, keep_low_frequencies=True)
    files = write_capture_folder(c, tmp_path / "from_python", named)
    assert sorted(f.name for f in files) == sorted(p.name for p in out.iterdir())
    for name in ("painting.png", "height.png", "normal.png", "confidence.png", "preview.png"):
        assert (tmp_path / "from_python" / name).read_bytes() == (out / name).read_bytes(), name
    assert json.loads((tmp_path / "from_python" / "params.json").read_text()) == params
    # the photos as a folder, with the lights matched by name
    photos_dir = tmp_path / "photos"
    photos_dir.mkdir()
    for n in names:
        (tmp_path / n).rename(photos_dir / n)
    write_lp(photos_dir / "lights.lp", names, lights)
    assert main(["capture", str(photos_dir), "-o", str(tmp_path / "again"), "--lights", str(photos_dir / "lights.lp")]) == 0
    assert json.loads((tmp_path / "again" / "capture.json").read_text())["colour_fitted"] > 0.9
    assert main(["capture", str(photos_dir), "-o", str(tmp_path / "grey"), "--dichromatic", "off"]) == 0
    assert json.loads((tmp_path / "grey" / "capture.json").read_text())["colour_fitted"] == 0.0
    with pytest.raises(SystemExit) as stop:
        main(["capture", str(photos_dir), "-o", str(tmp_path / "bad"), "--dichromatic", "maybe"])
    assert stop.value.code == 2 and "--dichromatic must be on or off" in capsys.readouterr().err


def test_without_lights_the_command_takes_the_lp_file_beside_the_photos_or_finds_the_sphere(gl, tmp_path, capsys):
    import json

    painting, h = _surface()
    photos, lights = _photos(gl, painting, h, 0.05, n=12)
    lp_dir, sphere_dir = tmp_path / "with_lp", tmp_path / "with_sphere"
    lp_dir.mkdir(), sphere_dir.mkdir()
    names = [f"p{k:02d}.png" for k in range(len(photos))]
    for n, img, shot in zip(names, photos, _with_sphere(photos, lights, (128 + 44, 48), 40.0, ground=128)):
        Image.fromarray(img).save(lp_dir / n)
        Image.fromarray(shot).save(sphere_dir / n)
    write_lp(lp_dir / "rti.lp", names, lights)
    assert main(["capture", str(lp_dir), "-o", str(tmp_path / "a")]) == 0
    assert f"lights from {lp_dir / 'rti.lp'} (found beside the photos)" in capsys.readouterr().err
    assert np.allclose(json.loads((tmp_path / "a" / "capture.json").read_text())["lights"], lights, atol=1e-6)
    # the photos named one by one: the folder that holds them is looked in
    assert main(["capture", *[str(lp_dir / n) for n in names], "-o", str(tmp_path / "b")]) == 0
    assert "found beside the photos" in capsys.readouterr().err
    write_lp(lp_dir / "other.lp", names, lights)
    assert main(["capture", str(lp_dir), "-o", str(tmp_path / "c")]) == 1
    assert "2 lights files beside the photos" in capsys.readouterr().err and not (tmp_path / "c").exists()
    # no .lp file: the sphere on the panel beside the painting is found, and the command says where
    assert main(["capture", str(sphere_dir), "-o", str(tmp_path / "d")]) == 0
    err = capsys.readouterr().err
    assert "lights from the shiny sphere found at 172.0,48.0,40.0" in err, err
    record = json.loads((tmp_path / "d" / "capture.json").read_text())
    assert record["sphere"] == pytest.approx([172.0, 48.0, 40.0], abs=0.3)
    assert _angles(np.array(record["lights"]), lights).max() <= 2.0
    # neither: the error says what to give
    (lp_dir / "rti.lp").unlink(), (lp_dir / "other.lp").unlink()
    assert main(["capture", str(lp_dir), "-o", str(tmp_path / "e")]) == 1
    err = capsys.readouterr().err
    assert "no shiny sphere was found" in err and "--lights" in err and "--sphere" in err
    assert not (tmp_path / "e").exists()


def test_photos_and_a_lights_file_are_paired_by_name_in_the_photos_order(tmp_path):
    photos = tmp_path / "photos"
    photos.mkdir()
    names = ["c.png", "a.jpg", "b.tif"]
    for n in names:
        Image.fromarray(np.full((4, 5, 3), 100, np.uint8)).save(photos / n)
    (photos / "notes.txt").write_text("not a photo")
    lights = np.array([L.direction for L in _lights(3)])
    write_lp(tmp_path / "rig.lp", [photos / n for n in names], lights)  # listed c, a, b
    (tmp_path / "rig.lp").write_text((tmp_path / "rig.lp").read_text().replace("c.png", "photos/c.png")
                                     .replace("a.jpg", "photos/a.jpg").replace("b.tif", "photos/b.tif"))
    given = capture_inputs([photos], tmp_path / "rig.lp")
    assert [p.name for p in given.photos] == ["a.jpg", "b.tif", "c.png"]  # the folder's images, in name order
    assert np.allclose(given.lights, lights[[1, 2, 0]]) and not given.found_beside
    assert given.lights_from() == f"lights from {tmp_path / 'rig.lp'}"
    # no photos given: the file's own, in its order
    alone = capture_inputs([], tmp_path / "rig.lp")
    assert [p.name for p in alone.photos] == names and np.allclose(alone.lights, lights)
    # beside the photos, found when neither lights nor a sphere is given; a sphere given skips the search
    write_lp(photos / "here.lp", names, lights)
    found = capture_inputs([photos])
    assert found.lights_file == photos / "here.lp" and found.found_beside
    assert found.lights_from().endswith("(found beside the photos)")
    assert capture_inputs([photos], sphere=(2, 2, 1)).lights is None
    # a photo the file does not name is refused, naming both
    Image.fromarray(np.full((4, 5, 3), 100, np.uint8)).save(photos / "d.png")
    with pytest.raises(InputError, match=r"here\.lp' \(found beside the photos\) gives no direction for 'd\.png'"):
        capture_inputs([photos])
    (photos / "here.lp").unlink()
    assert capture_inputs([photos]).lights is None  # lights to come from a sphere
    assert capture_inputs([photos], sphere=(3, 2, 1)).lights_from((3, 2, 1)) == "lights from the sphere at 3,2,1"
    with pytest.raises(InputError, match="no photos"):
        capture_inputs([tmp_path / "rig.lp"][:0])


def test_bad_captures_are_refused_by_name(tmp_path):
    rng = np.random.default_rng(0)
    img = lambda shape=(20, 30): rng.integers(20, 200, shape + (3,)).astype(np.uint8)  # noqa: E731
    good = np.array([L.direction for L in _lights(4)])
    with pytest.raises(InputError, match="at least 3 photos"):
        capture([img(), img()], good[:2])
    with pytest.raises(InputError, match="size of the first"):
        capture([img(), img(), img((21, 30)), img()], good)
    with pytest.raises(InputError, match="all the same or in one plane"):  # all in the plane x = 0
        capture([img() for _ in range(4)], np.array([[0, 0.6, 0.8], [0, 0.0, 1.0], [0, -0.6, 0.8], [0, 0.8, 0.6]]))
    with pytest.raises(InputError, match="all the same or in one plane"):
        capture([img() for _ in range(4)], np.repeat(good[:1], 4, axis=0))
    with pytest.raises(InputError, match="zero, not finite or too large"):
        capture([img() for _ in range(4)], np.vstack([good[:3], [[0, 0, 0]]]))
    with pytest.raises(InputError, match="unit vectors"):
        capture([img() for _ in range(4)], good * 2)
    with pytest.raises(InputError, match="all black"):
        capture([img(), img(), np.zeros((20, 30, 3), np.uint8), img()], good)
    (tmp_path / "a.lp").write_text("2\nmissing1.png 0 0 1\nmissing2.png 0 1 0\n")
    with pytest.raises(InputError, match="names 2 missing image"):
        read_lp(tmp_path / "a.lp")
    (tmp_path / "b.lp").write_text("3\nx.png 0 0\n")
    with pytest.raises(InputError, match="not an .lp file"):
        read_lp(tmp_path / "b.lp")
    assert main(["capture", str(tmp_path), "-o", str(tmp_path / "out")]) == 1  # a folder with no photos
    assert not (tmp_path / "out").exists()


def test_a_light_below_the_painting_is_refused_naming_its_photo(tmp_path):
    lights = np.array([L.direction for L in _lights(6)])
    lights[3] = (0.6, 0.0, -0.8)
    photos = [np.full((8, 8, 3), 128, np.uint8)] * 6
    with pytest.raises(InputError, match=r"the light of image 4 is below the painting's plane \(direction 0.600, 0.000, -0.800"):
        capture(photos, lights)
    names = [f"p{k}.png" for k in range(6)]
    lp = tmp_path / "lights.lp"
    write_lp(lp, names, lights)
    for n in names:
        Image.fromarray(photos[0]).save(tmp_path / n)
    with pytest.raises(InputError, match=r"lights file .* the light of p3.png is below the painting's plane"):
        read_lp(lp)
    lights[3] = (1.0, 0.0, 0.0)  # at the horizon: it lights no painting either
    with pytest.raises(InputError, match="the light of image 4 is in the painting's plane"):
        capture(photos, lights)


def test_a_circle_that_is_not_the_sphere_is_refused_naming_the_photo(gl, tmp_path, capsys):
    painting, h = _surface()
    photos, lights = _photos(gl, painting, h, 0.05, n=12)
    shots = _with_sphere(photos, lights, (128 + 44, 48), 40.0, ground=128)
    names = [f"p{k:02d}.png" for k in range(len(shots))]
    for n, shot in zip(names, shots):
        Image.fromarray(shot).save(tmp_path / n)
    # the right circle works; a circle on the painting, or one beside the sphere, says what is wrong
    assert main(["capture", str(tmp_path), "-o", str(tmp_path / "ok"), "--sphere", "172,48,40"]) == 0
    capsys.readouterr()
    for circle, message in (("64,48,40", "shows no highlight in that circle"),  # over the paint
                            ("160,48,40", "no highlight in that circle|below the painting's plane")):  # off the sphere's centre
        out = tmp_path / f"bad-{circle}"
        assert main(["capture", str(tmp_path), "-o", str(out), "--sphere", circle]) == 1
        err = capsys.readouterr().err
        assert re.search(message, err) and re.search(r"p\d\d\.png", err), err  # the photo is named
        assert not out.exists()


def test_lights_nearly_in_one_plane_are_warned_about(gl, tmp_path, capsys):
    painting, h = _surface(48, 64)
    # twelve lights from the left and the right only, a few degrees off the x-z plane
    lights = [Light.raking(az + off, el) for az, off, el in
              zip([0, 180] * 6, [2, -2, 1, -1, 3, -3, 0, 2, -2, 1, -1, 0], [20, 30, 40, 50, 60, 70, 25, 35, 45, 55, 65, 75])]
    c = capture(*_photos(gl, painting, h, 0.05, lights=lights))
    assert len(c.warnings) == 1 and "nearly in one plane" in c.warnings[0], c.warnings
    assert capture(*_photos(gl, painting, h, 0.05, n=12)).warnings == []  # lights all round: nothing to say


# ---------------------------------------------------------------- photos as cameras take them


@pytest.fixture(scope="module")
def painted():
    """impasto's painting of its bundled photo (seed 1): coloured paint with relief at the brushes' scale."""
    import impasto
    from impasto.samples import demo_photo_path

    return impasto.paint(np.asarray(Image.open(demo_photo_path()).convert("RGB")), seed=1)


def _raking(n, seed):
    """n lights at random azimuths, 20 to 65 degrees high, as a hand-held capture has them."""
    rng = np.random.default_rng(seed)
    return [Light.raking(float(a), float(e)) for a, e in zip(rng.uniform(0, 360, n), rng.uniform(20, 65, n))]


def _exposed(photos, factors):
    """The photos with their linear light multiplied by ``factors`` (one per photo), 8-bit sRGB again."""
    from impasto.color import linear_to_srgb, srgb_to_linear

    return [np.clip(np.rint(linear_to_srgb(np.clip(srgb_to_linear(p / 255.0) * f, 0, 1)) * 255), 0, 255).astype(np.uint8)
            for p, f in zip(photos, factors)]


def test_jpegs_with_half_resolution_colour_are_told_from_their_files_and_fitted_on_luminance(gl, painted, tmp_path):
    p = painted
    photos, lights = _photos(gl, p.painting, p.height, p.height_scale, specular=0.1, shadows=True, lights=_raking(16, 3))
    ref = np_normals(p.height, p.height_scale, "central")
    inner = (slice(4, -4), slice(4, -4))
    files = {}
    for kind, options in (("420", dict(quality=90, subsampling=2)), ("444", dict(quality=90, subsampling=0)), ("png", {})):
        folder = tmp_path / kind
        folder.mkdir()
        for k, img in enumerate(photos):
            Image.fromarray(img).save(folder / f"p{k:02d}.{'png' if kind == 'png' else 'jpg'}", **options)
        files[kind] = sorted(folder.iterdir())
    from impasto.capture import colour_subsampled

    assert [colour_subsampled(f[0]) for f in files.values()] == [True, False, False]
    errors = {}
    for kind, paths in files.items():
        c = capture(paths, lights)
        assert c.fit == ("highlights by colour" if kind == "420" else "colour"), kind
        errors[kind] = float(_angles(c.normals, ref)[inner].mean())
    # the same 4:2:0 photos as arrays: Python says how their colour was stored
    as_arrays = [np.asarray(Image.open(f).convert("RGB")) for f in files["420"]]
    on_colour = capture(as_arrays, lights)  # (arrays: the colour taken as full resolution)
    told = capture(as_arrays, lights, colour_resolution="half")
    assert on_colour.fit == "colour" and told.fit == "highlights by colour"
    assert np.array_equal(told.normals, capture(files["420"], lights).normals)
    assert errors["png"] <= 0.5 and errors["444"] <= 4.5 and errors["420"] <= 5.0, errors
    luminance_only = float(_angles(capture(files["420"], lights, dichromatic=False).normals, ref)[inner].mean())
    assert errors["420"] < luminance_only, (errors, luminance_only)


def test_a_flat_canvas_comes_back_flat_though_the_normals_carry_a_small_tilt_and_bowl():
    """Paint at the brushes' scale on a flat canvas, its normals off by a 1 degree tilt and a bowl of up to 2
    degrees (what a fit's small systematic errors look like): integrated as a flat canvas, the heights are
    the paint's; with every frequency kept they are a tilted bowl."""
    rng = np.random.default_rng(0)
    h, w = 128, 192
    y, x = np.mgrid[0:h, 0:w]
    z = np.zeros((h, w))
    for _ in range(40):  # strokes 6 to 24 pixels across
        k, turn, phase = rng.uniform(2 * np.pi / 24, 2 * np.pi / 6), rng.uniform(0, np.pi), rng.uniform(0, 2 * np.pi)
        z += rng.uniform(0.2, 1.0) * np.sin(k * (np.cos(turn) * x + np.sin(turn) * y) + phase)
    z = 0.02 * (z - z.min()) / np.ptp(z)
    exact = np_normals(z, 1.0, "central")
    r = np.hypot(x - w / 2, y - h / 2) / (h / 2)
    around = np.arctan2(y - h / 2, x - w / 2)
    off = exact.copy()
    off[..., 0] += np.radians(1.0) + np.radians(2.0) * r / r.max() * np.cos(around)
    off[..., 1] -= np.radians(2.0) * r / r.max() * np.sin(around)
    off /= np.linalg.norm(off, axis=-1, keepdims=True)
    corr = lambda a: float(np.corrcoef(a.ravel(), z.ravel())[0, 1])  # noqa: E731
    assert corr(integrate_normals(exact)) >= 0.999 and corr(integrate_normals(exact, keep_low_frequencies=True)) >= 0.999
    assert corr(integrate_normals(off)) >= 0.8
    assert corr(integrate_normals(off, keep_low_frequencies=True)) <= 0.4
    # the bowl near lights leave is taken out whole, the paint kept
    from impasto.capture import without_bowl

    bowl = 0.03 * ((x - w / 2) ** 2 + 0.5 * (y - h / 2) ** 2) / h ** 2 + 0.005 * x / h
    assert corr(z + bowl) <= 0.6 and corr(without_bowl(z + bowl)) >= 0.99


def test_photos_brighter_than_the_rest_are_found_and_taken_out(gl, painted):
    p = painted
    photos, lights = _photos(gl, p.painting, p.height, p.height_scale, specular=0.1, shadows=True, lights=_raking(16, 3))
    ref = np_normals(p.height, p.height_scale, "central")
    inner = (slice(4, -4), slice(4, -4))
    even = capture(_exposed(photos, [0.6] * 16), lights)
    two = capture(_exposed(photos, [0.9 if k in (2, 9) else 0.6 for k in range(16)]), lights)
    assert np.array_equal(even.gains, np.ones(16))
    assert two.gains[[2, 9]] == pytest.approx([1.5, 1.5], abs=0.02)
    assert np.array_equal(np.delete(two.gains, [2, 9]), np.ones(14))
    e_even, e_two = (float(_angles(c.normals, ref)[inner].mean()) for c in (even, two))
    assert e_two <= 1.05 * e_even, (e_even, e_two)
    # each photo's share of pixels in shadow: the lower the light, the more
    assert even.shadowed.shape == (16,) and np.corrcoef(even.shadowed, lights[:, 2])[0, 1] <= -0.7
    assert even.shadowed[int(np.argmin(lights[:, 2]))] > 0.05


def _near_photos(gl, painting, h, s, directions, distance, exposure):
    """Photos under point lights ``distance`` painting heights from the centre along ``directions``, with the
    inverse-square falloff (normalised at the centre) and ``exposure`` applied in linear light."""
    from impasto.color import linear_to_srgb, srgb_to_linear
    from impasto.gl import Renderer

    rows, cols = h.shape
    x = (np.arange(cols) + 0.5) / rows - cols / rows / 2
    y = 0.5 - (np.arange(rows) + 0.5) / rows
    points = np.stack(np.broadcast_arrays(x[None, :], y[:, None], np.zeros((1, 1))), axis=-1)
    r = Renderer(painting, h)
    out = []
    try:
        for d in directions:
            img = r.render(RenderSettings(mode="normal", height_scale=s, samples=1, shadows=False, occlusion=False,
                                          light=Light.point(tuple(distance * d)), material=Material(ambient=0.0, specular=(0.0,) * 3)))
            falloff = (distance / np.linalg.norm(distance * d - points, axis=-1)) ** 2
            lin = srgb_to_linear(img / 255.0) * (exposure * falloff)[..., None]
            out.append(np.clip(np.rint(linear_to_srgb(np.clip(lin, 0, 1)) * 255), 0, 255).astype(np.uint8))
    finally:
        r.release()
    return out


def test_near_lights_are_fitted_pixel_by_pixel(gl, tmp_path, capsys):
    painting, h = _surface()
    directions = np.array([L.direction for L in _lights(16)])
    distance = 1.5 * h.shape[1] / h.shape[0]  # one and a half painting widths
    near = _near_photos(gl, painting, h, 0.05, directions, distance, 0.7)
    far, _ = _photos(gl, painting, h, 0.05, lights=list(map(Light.directional, directions)))
    far = _exposed(far, [0.56] * 16)  # as bright as the near lights on average
    ref = np_normals(h, 0.05, "central")
    inner = (slice(3, -3), slice(3, -3))
    error = lambda c: float(_angles(c.normals, ref)[inner].mean())  # noqa: E731
    e_far = error(capture(far, directions))
    e_near = error(capture(near, directions, light_distance=distance))
    e_wrong = error(capture(near, directions))  # the far-light model for near lights
    assert e_near <= 1.2 * e_far and e_wrong >= 10.0, (e_far, e_near, e_wrong)
    positions = capture(near, light_positions=distance * directions)
    assert np.array_equal(positions.normals, capture(near, directions, light_distance=distance).normals)
    # the command: --light-distance, or an .lp file of positions with --light-positions
    names = []
    for k, img in enumerate(near):
        Image.fromarray(img).save(tmp_path / f"n{k:02d}.png")
        names.append(f"n{k:02d}.png")
    write_lp(tmp_path / "dome.lp", names, directions)
    write_lp(tmp_path / "positions.lp", names, distance * directions)
    assert main(["capture", "-o", str(tmp_path / "a"), "--lights", str(tmp_path / "dome.lp"), "--light-distance", str(distance)]) == 0
    assert main(["capture", "-o", str(tmp_path / "b"), "--lights", str(tmp_path / "positions.lp"), "--light-positions"]) == 0
    import json

    a, b = (json.loads((tmp_path / d / "capture.json").read_text()) for d in "ab")
    assert np.allclose(a["light_positions"], distance * directions, atol=1e-5) and np.allclose(b["light_positions"], a["light_positions"])
    na, nb = (np.asarray(Image.open(tmp_path / d / "normal.png"), np.int16) for d in "ab")  # (.lp: 6 decimals)
    assert np.abs(na - nb).max() <= 1
    capsys.readouterr()
    with pytest.raises(SystemExit):
        main(["capture", "-o", str(tmp_path / "c"), "--lights", str(tmp_path / "dome.lp"), "--light-distance", "0.1"])
    assert "--light-distance" in capsys.readouterr().err
    write_lp(tmp_path / "close.lp", names, 0.1 * directions)
    assert main(["capture", "-o", str(tmp_path / "d"), "--lights", str(tmp_path / "close.lp"), "--light-positions"]) == 1
    assert "0.25 away" in capsys.readouterr().err and not (tmp_path / "d").exists()
