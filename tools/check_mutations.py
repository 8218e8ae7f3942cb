"""Make each slip the known-answer tests are meant to catch, run them, and say whether they did.

Each mutation is one textual edit of a shipped file (a changed stencil weight, a dropped half vector, a
flipped slope, ...). For each: the edit is made, the tests run, the file is restored. A mutation that
leaves the tests green is a hole in the suite.

    python tools/check_mutations.py          # from the repository root; about 10 s a mutation
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
GLSL = "src/impasto/shaders/include/impasto.glsl"
TESTS = ["tests/test_known_answers.py", "tests/test_navigation.py"]

#: (what, file, text, replacement)
MUTATIONS = [
    ("Sobel weights", GLSL, "impasto_slope_3x3(heights, p, 1.0, 2.0, 8.0)", "impasto_slope_3x3(heights, p, 1.0, 3.0, 10.0)"),
    ("Scharr weights", GLSL, "impasto_slope_3x3(heights, p, 3.0, 10.0, 32.0)", "impasto_slope_3x3(heights, p, 1.0, 2.0, 8.0)"),
    ("light direction for the half vector", GLSL, "dot(n, normalize(l + v))", "dot(n, l)"),
    ("a vertex normal's slope sign", "src/impasto/shaders/surface.vert",
     "height_at(in_uv + du) - height_at(in_uv - du)", "height_at(in_uv - du) - height_at(in_uv + du)"),
    ("midlevel ignored in rendering", GLSL, "normal * (s * (h - midlevel))", "normal * (s * h)"),
    ("midlevel ignored in glTF positions", "src/impasto/export.py", "offset = height_scale * (h - midlevel)",
     "offset = height_scale * h"),
    ("back-face normal flip removed", "src/impasto/shaders/surface.frag", "        n = -n;", "        n = n;"),
    ("glTF tangent handedness forced to +1", "src/impasto/export.py",
     "w = np.where((bitangent * tv).sum(1) < 0, np.float32(-1), np.float32(1))", "w = np.ones(len(t), np.float32)"),
    ("top view zoom ignored", "src/impasto/camera.py", "half_w, half_h = half_w / c.zoom, half_h / c.zoom", "pass"),
    ("pan at one unit per view height", "src/impasto/navigation.py",
     "k = self.frame(self.settings).units_per_px", "k = 1.0 / 300"),
]


def main() -> int:
    holes = 0
    for what, rel, text, replacement in MUTATIONS:
        path = ROOT / rel
        original = path.read_text()
        if text not in original:
            print(f"{what}: the text to change is gone from {rel}; update this list")
            holes += 1
            continue
        try:
            path.write_text(original.replace(text, replacement, 1))
            run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", *TESTS],
                                 cwd=ROOT, capture_output=True, text=True)
        finally:
            path.write_text(original)
        caught = run.returncode != 0
        holes += not caught
        print(f"{'caught' if caught else 'MISSED'}  {what}")
    print(f"{len(MUTATIONS) - holes} of {len(MUTATIONS)} mutations caught")
    return 1 if holes else 0


if __name__ == "__main__":
    sys.exit(main())
