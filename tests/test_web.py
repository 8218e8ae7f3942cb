"""The web page (impasto web): written from the package's own shaders, opened in a real browser.

The browser is Debian's ``chromium`` driven by Playwright (no browser downloaded), headless, with
software WebGL2 (SwiftShader) and every request but the page's own file blocked. Outside CI the browser
tests skip, saying why, where chromium or Playwright is missing; in CI they fail."""

import base64
import io
import json
import math
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import impasto
from impasto.gl.programs import compose, glsl_es
from impasto.settings_file import settings_from_dict
from impasto.web import WEB_SHADERS, write_page

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHROMIUM_ARGS = ["--use-angle=swiftshader", "--enable-unsafe-swiftshader"]


def _painting(tmp_path, rows=96, cols=144, seed=0):
    """A small painting and a relief of round strokes (16-bit), as files."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:rows, 0:cols]
    h = np.zeros((rows, cols))
    for _ in range(40):
        cy, cx, r = rng.uniform(0, rows), rng.uniform(0, cols), rng.uniform(3, 12)
        h = np.maximum(h, np.clip(1 - ((y - cy) ** 2 + (x - cx) ** 2) / r ** 2, 0, None) ** 0.5 * rng.uniform(0.3, 1))
    paint = np.stack([(x * 255 // cols), (y * 255 // rows), rng.integers(40, 220, (rows, cols))], -1).astype(np.uint8)
    Image.fromarray(paint).save(tmp_path / "paint.png")
    Image.fromarray(np.round(h * 65535).astype(np.uint16)).save(tmp_path / "height.png")
    return tmp_path / "paint.png", tmp_path / "height.png"


@pytest.fixture(scope="module")
def playwright():
    if not CHROMIUM or not _has_playwright():
        if os.environ.get("CI"):
            raise RuntimeError("the web page's tests need Debian's chromium and Playwright (pip install playwright)")
        pytest.skip("no chromium or no Playwright: apt install chromium; pip install playwright")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        yield p


@pytest.fixture(scope="module")
def browser(playwright):
    b = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
    yield b
    b.close()


def _has_playwright():
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return False
    return True


class Opened:
    """A page opened from file:// with the network blocked: what it asked for and said is kept."""

    def __init__(self, browser, path: Path, hash_: str = ""):
        self.page = browser.new_page(viewport={"width": 720, "height": 480})
        self.requests, self.errors = [], []
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))

        def route(r):
            self.requests.append(r.request.url)
            return r.continue_() if r.request.url.split("#")[0] == path.as_uri() else r.abort()

        self.page.route("**/*", route)
        self.page.goto(path.as_uri() + hash_)

    def ready(self):
        return self.page.evaluate("() => window.impasto.ready.then(() => true)")

    def snapshot(self, settings: dict) -> np.ndarray:
        url = self.page.evaluate("(s) => window.impasto.snapshot(s)", settings)
        return np.asarray(Image.open(io.BytesIO(base64.b64decode(url.split(",", 1)[1]))).convert("RGB"))

    def settings(self) -> dict:
        return self.page.evaluate("() => window.impasto.settings()")


def _psnr(a, b) -> float:
    mse = float(np.mean((np.asarray(a, float) - np.asarray(b, float)) ** 2))
    return 10 * math.log10(255.0 ** 2 / max(mse, 1e-9))


def test_the_page_s_shaders_are_the_package_s_own_as_glsl_es():
    """Each shader the page compiles is the composed source impasto render compiles, its #version line
    turned into GLSL ES 3.00's header; a compute shader has no such form."""
    for name in WEB_SHADERS:
        es, desktop = glsl_es(name), compose(name)[0]
        assert es.startswith("#version 300 es\nprecision highp float;")
        assert es.split("\n", 5)[5] == desktop.split("\n", 1)[1], name
    with pytest.raises(impasto.ShaderError, match="only #version 330 shaders"):
        glsl_es("horizons.comp")


def test_a_change_to_a_shader_changes_the_page(tmp_path, monkeypatch):
    from impasto.gl import programs

    paint, height = _painting(tmp_path)
    real = programs.shader_source
    changed = lambda name: real(name).replace("out vec4 f_color;", "out vec4 f_color; // changed")  # noqa: E731
    monkeypatch.setattr(programs, "shader_source", lambda name: changed(name) if name == "surface.frag" else real(name))
    page = write_page(paint, height, tmp_path / "page.html")
    html = page.files[0].read_text()
    data = json.loads(html.split('id="impasto-data">', 1)[1].split("</script>", 1)[0])
    assert "out vec4 f_color; // changed" in data["shaders"]["surface.frag"]


def test_the_page_is_one_file_that_names_no_other(tmp_path):
    """No URL of the network anywhere in it, its images inlined; a 1-megapixel painting as JPEG under 3 MB."""
    rows, cols = 816, 1224  # 1 MP
    photo = np.asarray(Image.open(Path(impasto.__file__).parent / "data" / "coffee.png").convert("RGB").resize((cols, rows)))
    Image.fromarray(photo).save(tmp_path / "big.png")
    y, x = np.mgrid[0:rows, 0:cols]
    Image.fromarray((32767 + 30000 * np.sin(x / 7.0) * np.cos(y / 5.0)).astype(np.uint16)).save(tmp_path / "h.png")
    page = write_page(tmp_path / "big.png", tmp_path / "h.png", tmp_path / "page.html")
    html = page.files[0].read_text()
    assert "http://" not in html and "https://" not in html and "src=\"" not in html.split("<script", 1)[1]
    assert page.files == (tmp_path / "page.html",) and page.weight == (tmp_path / "page.html").stat().st_size
    assert page.weight < 3_000_000, page.weight


def test_a_folder_page_keeps_its_images_beside_it(tmp_path):
    paint, height = _painting(tmp_path)
    page = write_page(paint, height, tmp_path / "site", image_format="webp", quality=80)
    assert sorted(p.name for p in (tmp_path / "site").iterdir()) == ["height.webp", "index.html", "painting.webp"]
    html = (tmp_path / "site" / "index.html").read_text()
    assert '"painting":"painting.webp"' in html and "base64" not in html
    assert page.weight == sum(p.stat().st_size for p in (tmp_path / "site").iterdir())


def test_a_folder_page_draws_served_over_http(tmp_path, browser):
    """The folder page loads its two images by URL: served over HTTP (what it is for), it draws what
    impasto render draws and asks for nothing but its own three files."""
    import functools
    import http.server
    import threading

    paint, height = _painting(tmp_path)
    write_page(paint, height, tmp_path / "site", image_format="png")
    handler = functools.partial(http.server.SimpleHTTPRequestHandler, directory=str(tmp_path / "site"))
    handler.log_message = lambda *args: None
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    origin = f"http://127.0.0.1:{server.server_address[1]}/"
    page = browser.new_page()
    asked = []
    page.route("**/*", lambda r: (asked.append(r.request.url), r.continue_() if r.request.url.startswith(origin) else r.abort()))
    try:
        page.goto(origin + "index.html")
        assert page.evaluate("() => window.impasto.ready.then(() => true)")
        url = page.evaluate("() => window.impasto.snapshot({size: [288, 192]})")
        got = np.asarray(Image.open(io.BytesIO(base64.b64decode(url.split(",", 1)[1]))).convert("RGB"))
        assert _psnr(got, impasto.render(paint, height, size=(288, 192))) >= 35.0
        assert sorted(u[len(origin):] for u in asked) == ["height.webp", "index.html", "painting.png"], asked
    finally:
        page.close()
        server.shutdown()
        server.server_close()


def test_a_painting_s_name_is_text_in_the_page(tmp_path):
    """A file name with HTML in it, or with the page's own placeholders, stays the painting's name."""
    paint, height = _painting(tmp_path)
    named = tmp_path / "<b>&x-IMPASTO_TITLE-_*IMPASTO_DATA*_.png"
    paint.rename(named)
    html = write_page(named, height, tmp_path / "page.html").files[0].read_text()
    assert "<title>&lt;b&gt;&amp;x-IMPASTO_TITLE-_*IMPASTO_DATA*_.png: impasto</title>" in html
    assert html.count('id="impasto-data"') == 1 and "<b>&x" not in html.split('id="impasto-data"')[0]


def test_the_heights_keep_16_bits_in_the_page(tmp_path):
    from impasto.web import height_bytes

    h = np.random.default_rng(1).integers(0, 65536, (17, 23)).astype(np.float64) / 65535.0
    data, (lo, hi) = height_bytes(h)
    rgb = np.asarray(Image.open(io.BytesIO(data))).astype(np.int64)
    assert (lo, hi) == (0.0, 1.0)
    assert np.array_equal(rgb[..., 0] * 256 + rgb[..., 1], np.round(h * 65535).astype(np.int64))


def test_bad_options_name_what_was_expected(tmp_path):
    paint, height = _painting(tmp_path)
    with pytest.raises(impasto.InputError, match="quality"):
        write_page(paint, height, tmp_path / "p.html", quality=0)
    with pytest.raises(impasto.InputError, match="image format must be one of jpeg, webp, png; got 'gif'"):
        write_page(paint, height, tmp_path / "p.html", image_format="gif")
    with pytest.raises(impasto.InputError, match="plane"):
        write_page(paint, height, tmp_path / "p.html", mesh="sphere")
    with pytest.raises(impasto.InputError, match="no wireframe"):
        write_page(paint, height, tmp_path / "p.html", wireframe="overlay")
    with pytest.raises(impasto.InputError, match="a .html file or a folder; got .*p.png"):
        write_page(paint, height, tmp_path / "p.png")
    assert not (tmp_path / "p.html").exists()


# the cases drawn in the browser against impasto render: (settings, least PSNR)
CASES = [
    (dict(size=[288, 192]), 35.0),
    (dict(size=[288, 192], mode="normal", shadows=False, occlusion=False), 35.0),
    (dict(size=[288, 192], mode="displacement"), 35.0),
    (dict(size=[288, 192], mode="texture"), 35.0),
    (dict(size=[288, 192], material={"blend": 0.0}), 35.0),
    (dict(size=[288, 192], light={"kind": "point", "position": [0.4, 0.3, 0.8]}), 35.0),
    (dict(size=[288, 192], camera={"preset": "oblique"}, light_size=0.0), 30.0),
    (dict(size=[240, 160], camera={"preset": "grazing"}, light={"kind": "directional", "direction": [-0.9, 0.2, 0.35]}), 30.0),
    (dict(size=[240, 160], camera={"preset": "oblique", "azimuth": -60.0}, shadows=False, mode="normal"), 30.0),
]


def test_the_page_draws_what_impasto_render_draws(tmp_path, browser):
    """impasto.snapshot(s) against impasto render with the same settings, painting stored losslessly:
    at least 35 dB for top views, 30 dB for oblique and grazing ones, in every mode, lighting only,
    shadows on and off, point and directional lights. The page opens from file:// and asks for nothing."""
    paint, height = _painting(tmp_path)
    path = write_page(paint, height, tmp_path / "page.html", image_format="png", height_scale=0.08).files[0]
    opened = Opened(browser, path)
    assert opened.ready() and opened.errors == []
    assert "Chrom" in opened.page.evaluate("() => navigator.userAgent") and browser.version  # Debian's chromium
    base = opened.settings()
    scores = {}
    for case, least in CASES:
        got = opened.snapshot(case)
        s = settings_from_dict({**base, **case, "material": {**base["material"], **case.get("material", {})}})
        want = impasto.render(paint, height, settings=s)
        assert got.shape == want.shape == (case["size"][1], case["size"][0], 3)
        scores[json.dumps(case)] = _psnr(got, want)
        assert scores[json.dumps(case)] >= least, scores
    assert opened.requests == [path.as_uri()], opened.requests  # nothing but the page itself
    # the shadows and the lighting-only view are there to be seen (not a flat picture either way)
    low = {"kind": "directional", "direction": [1, 0, 0.2]}
    plain = opened.snapshot(dict(size=[288, 192], shadows=False, occlusion=False, light=low))
    shadowed = opened.snapshot(dict(size=[288, 192], shadows=True, occlusion=False, light=low))
    assert np.abs(plain.astype(int) - shadowed).mean() > 2.0
    opened.page.close()


def test_a_drag_moves_the_light_as_documented_and_the_link_keeps_the_view(tmp_path, browser):
    """In the top view a press at the window's centre puts the light overhead; a drag to the middle of
    the right edge lays it low from +x (RTI's hemisphere under the pointer). Settings changed go to the
    URL's hash, and a page opened on that link shows them."""
    paint, height = _painting(tmp_path)
    path = write_page(paint, height, tmp_path / "page.html").files[0]
    opened = Opened(browser, path)
    assert opened.ready()
    opened.page.keyboard.press("h")  # the panel hidden: the whole window is the painting's
    assert opened.page.is_hidden("#panel") and opened.page.is_visible("#show")
    mouse = opened.page.mouse
    mouse.move(360, 240)
    mouse.down()
    d = opened.settings()["light"]["direction"]
    assert d[2] > 0.999, d
    mouse.move(600, 240, steps=4)
    mouse.move(719, 240, steps=2)
    mouse.up()
    d = opened.settings()["light"]["direction"]
    assert d[0] > 0.95 and abs(d[1]) < 0.05 and 0 < d[2] < 0.3, d
    opened.page.evaluate("() => window.impasto.set({mode: 'normal', camera: {preset: 'oblique'}, height_scale: 0.07})")
    link = opened.page.evaluate("() => location.hash")
    assert link
    again = Opened(browser, path, link)
    assert again.ready()
    s = again.settings()
    assert (s["mode"], s["camera"]["preset"], s["height_scale"]) == ("normal", "oblique", 0.07)
    assert np.allclose(s["light"]["direction"], d)
    opened.page.close(), again.page.close()


def test_a_crafted_link_changes_only_what_a_link_may_within_range(tmp_path, browser):
    """A link may set what the page's own links write, each within the settings files' ranges: a huge grid,
    a zoom of 1e9, a point light without a position and a mode that is none are ignored, and said."""
    import urllib.parse

    paint, height = _painting(tmp_path)
    path = write_page(paint, height, tmp_path / "page.html").files[0]
    crafted = {"grid": 100000, "mode": "normal", "height_scale": 0.07, "camera": {"preset": "oblique", "zoom": 1e9},
               "light": {"kind": "point"}, "material": {"blend": 0.5, "shininess": 1e9}}
    opened = Opened(browser, path, "#" + urllib.parse.quote(json.dumps(crafted)))
    assert opened.ready()
    s = opened.settings()
    assert (s["mode"], s["height_scale"], s["camera"]["preset"]) == ("normal", 0.07, "top")  # (the camera: ignored whole)
    assert "grid" not in s  # (the page's settings hold no grid: a link cannot bring one)
    assert s["light"]["kind"] == "directional" and s["material"]["blend"] == 1.0
    said = opened.page.inner_text("#message")
    assert "grid, camera, light, material" in said and "ignored" in said, said
    assert not opened.errors, opened.errors
    opened.page.close()


def test_a_painting_larger_than_the_browser_s_textures_is_scaled_and_says_so(tmp_path, browser):
    rows, cols = 8, 8400  # wider than SwiftShader's 8192
    Image.fromarray(np.full((rows, cols, 3), 128, np.uint8)).save(tmp_path / "wide.png")
    Image.fromarray(np.zeros((rows, cols), np.uint16)).save(tmp_path / "wide_h.png")
    path = write_page(tmp_path / "wide.png", tmp_path / "wide_h.png", tmp_path / "wide.html", image_format="png").files[0]
    opened = Opened(browser, path)
    assert opened.ready()
    messages = " ".join(opened.page.evaluate("() => window.impasto.messages"))
    assert "larger than this browser's textures" in messages and "8400x8" in messages, messages
    assert opened.snapshot(dict(size=[840, 1])).shape == (1, 840, 3)
    opened.page.close()


def test_without_float_targets_the_page_draws_what_it_can_and_says_so(tmp_path, browser):
    """A browser without EXT_color_buffer_float: no slope or occlusion textures can be made, the shadows
    are kept in 8 bits; the page says so, draws the texture mode as impasto render does and the
    displacement mode with its shadows."""
    paint, height = _painting(tmp_path)
    path = write_page(paint, height, tmp_path / "page.html", image_format="png").files[0]
    page = browser.new_page()
    page.add_init_script("""{ const get = WebGL2RenderingContext.prototype.getExtension;
        WebGL2RenderingContext.prototype.getExtension = function (name) {
          return name === "EXT_color_buffer_float" ? null : get.call(this, name); }; }""")
    page.goto(path.as_uri())
    assert page.evaluate("() => window.impasto.ready.then(() => true)")
    assert "EXT_color_buffer_float" in " ".join(page.evaluate("() => window.impasto.messages"))
    for settings, options in ((dict(mode="texture"), dict(mode="texture")),
                              (dict(mode="displacement", occlusion=False, camera={"preset": "oblique"},
                                    light={"kind": "directional", "direction": list(impasto.Light.raking(0.0, 14.0).direction)}),
                               dict(mode="displacement", occlusion=False, camera="oblique", light_azimuth=0.0, light_elevation=14.0))):
        url = page.evaluate("(s) => window.impasto.snapshot(s)", {"size": [288, 192], **settings})
        got = np.asarray(Image.open(io.BytesIO(base64.b64decode(url.split(",", 1)[1]))).convert("RGB"))
        want = impasto.render(paint, height, size=(288, 192), **options)
        assert _psnr(got, want) >= 30.0, settings
        if settings["mode"] == "displacement":  # its shadows are there
            assert _psnr(got, impasto.render(paint, height, size=(288, 192), shadows=False, **options)) < _psnr(got, want) - 3
    page.close()


def test_without_webgl2_the_page_shows_the_painting_and_says_why(tmp_path, playwright):
    paint, height = _painting(tmp_path)
    path = write_page(paint, height, tmp_path / "page.html").files[0]
    b = playwright.chromium.launch(executable_path=CHROMIUM, args=["--disable-webgl", "--disable-3d-apis"])
    try:
        page = b.new_page()
        page.goto(path.as_uri())
        assert page.is_visible("#fallback-image") and "no WebGL2" in page.inner_text("#fallback-why")
        assert page.evaluate("() => window.impasto.ready.then(() => 'drawn', (e) => e.message)") == "no WebGL2"
    finally:
        b.close()


def test_on_a_phone_the_page_starts_with_the_painting_and_the_panel_a_tap_away(tmp_path, browser):
    paint, height = _painting(tmp_path)
    path = write_page(paint, height, tmp_path / "page.html").files[0]
    page = browser.new_page(viewport={"width": 390, "height": 700}, device_scale_factor=3, has_touch=True)
    page.goto(path.as_uri())
    assert page.evaluate("() => window.impasto.ready.then(() => true)")
    assert page.is_hidden("#panel") and page.is_visible("#show")
    # drawn at the screen's own pixels: 3 device pixels per CSS pixel
    assert page.evaluate("() => [document.getElementById('view').width, document.getElementById('view').height]") == [1170, 2100]
    page.tap("#show")
    assert page.is_visible("#panel")
    page.close()


def test_the_command_writes_the_page_and_says_its_weight(tmp_path, capsys):
    from impasto.cli import main

    paint, height = _painting(tmp_path)
    assert main(["web", str(paint), str(height), "-o", str(tmp_path / "p.html"), "--camera", "oblique", "--quality", "70"]) == 0
    said = capsys.readouterr().err
    assert f"wrote {tmp_path / 'p.html'}" in said and "MB in 1 file(s)" in said
    html = (tmp_path / "p.html").read_text()
    assert '"camera":{"preset":"oblique"}' in html
    assert main(["web", str(paint), str(height), "-o", str(tmp_path / "p.png")]) != 0
    assert "p.png" in capsys.readouterr().err and not (tmp_path / "p.png").exists()
