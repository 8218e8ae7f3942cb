"""Pinned pictures: the paper's figures (impasto.figures) on a small fixed painting, each panel compared
with a reference image kept in ``tests/reference``.

The inputs are a 180x120 crop of a painting of the bundled photo (``painting.png``, 16-bit
``height.png``), stored beside the references, so the painter's changes do not move them. A panel
passes when at most 0.5 % of its pixels differ by more than 2 levels and none by more than 48 (room for
another llvmpipe's float rounding and wireframe rasterisation, not for a changed picture). On failure
the rendered panel, the reference and a diff image (differences times 4) are written and named in the
message, so the change can be looked at.

After a deliberate change to a picture, look at the new panels, then remake the references with

    python tests/test_reference_images.py --update
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

REFERENCE = Path(__file__).resolve().parent / "reference"
PANEL_WIDTH = 128
HEIGHT_SCALE = 0.0228  # the painting's own (its params.json)
#: The fraction of pixels that may differ by more than MINOR levels, and the largest difference allowed.
TOLERANCE = (0.005, 2, 48)


def panels() -> dict[str, object]:
    """``{file name: RenderSettings}`` of every rendered panel of the paper's figures, at PANEL_WIDTH."""
    from impasto.figures import FIGURE_DEFAULTS, figure_panels
    from impasto.io import read_painting
    from impasto.scene import RenderSettings

    h, w = read_painting(REFERENCE / "painting.png").shape[:2]
    base = RenderSettings(height_scale=HEIGHT_SCALE, size=(PANEL_WIDTH, round(PANEL_WIDTH * h / w)), **FIGURE_DEFAULTS)
    out = {}
    for name, (_, row) in figure_panels(base).items():
        for k, panel in enumerate(row):
            if panel.settings is not None:  # (the decal and heightfield panels show the inputs)
                out[f"{name}_{'abcd'[k]}.png"] = panel.settings
    return out


def render_panels(names=None) -> dict[str, np.ndarray]:
    from impasto.gl import Renderer
    from impasto.io import read_height, read_painting

    renderer = Renderer(read_painting(REFERENCE / "painting.png"), read_height(REFERENCE / "height.png"))
    try:
        return {name: renderer.render(s) for name, s in panels().items() if names is None or name in names}
    finally:
        renderer.release()


def compare(actual: np.ndarray, reference: np.ndarray) -> tuple[bool, str]:
    if actual.shape != reference.shape:
        return False, f"shape {actual.shape}, reference {reference.shape}"
    diff = np.abs(actual.astype(int) - reference.astype(int)).max(axis=-1)
    share, minor, worst = TOLERANCE
    over = float((diff > minor).mean())
    ok = over <= share and int(diff.max()) <= worst
    return ok, f"{100 * over:.2f} % of pixels differ by more than {minor} levels, at most {int(diff.max())}"


@pytest.fixture(scope="module")
def rendered(gl_context):
    return render_panels()


@pytest.mark.parametrize("name", sorted(panels()))
def test_panel_matches_its_reference(rendered, name, tmp_path):
    reference_file = REFERENCE / name
    assert reference_file.is_file(), f"no reference {reference_file}: run python {Path(__file__).name} --update"
    actual = rendered[name]
    reference = np.asarray(Image.open(reference_file).convert("RGB"))
    ok, how = compare(actual, reference)
    if not ok:
        Image.fromarray(actual).save(tmp_path / f"actual_{name}")
        if actual.shape == reference.shape:
            diff = np.clip(np.abs(actual.astype(int) - reference.astype(int)) * 4, 0, 255).astype(np.uint8)
            Image.fromarray(np.concatenate([reference, actual, diff], axis=1)).save(tmp_path / f"diff_{name}")
        pytest.fail(f"{name}: {how}; reference | rendered | difference x4 in {tmp_path / ('diff_' + name)}")


def test_the_references_tell_the_figures_apart():
    """The tolerance is far below what tells two panels apart: the check can fail."""
    refs = {name: np.asarray(Image.open(REFERENCE / name).convert("RGB")) for name in sorted(panels())}
    names = list(refs)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            if refs[a].shape == refs[b].shape:
                assert not compare(refs[a], refs[b])[0], (a, b)


if __name__ == "__main__":
    if sys.argv[1:] != ["--update"]:
        sys.exit(__doc__)
    for name, image in render_panels().items():
        Image.fromarray(image).save(REFERENCE / name, optimize=True)
        print("wrote", REFERENCE / name)
