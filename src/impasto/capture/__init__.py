"""Real paintings in: normals, albedo and relief from photos taken from one camera under moving light
(photometric stereo), written as a painting folder that every impasto command takes.

Conventions (docs/DESIGN.md): the painting is 1 unit tall, x to the right, y up, z out of it towards the
camera, which looks straight at it (orthographic). A light direction points towards the light; near
lights are positions in those units, origin at the painting's centre. Photos are decoded from sRGB to
linear light (16-bit and float kept).

1. Lights (``lights.py``): from an ``.lp`` file (RTI tools' format: the count, then ``name x y z`` per
   image; directions towards the light, y up, or positions) or from the highlight on a shiny sphere in
   the photos (:func:`sphere_lights`), whose circle is given or found (:func:`find_sphere`).
2. Normals and albedo per pixel (``fit.py``, :func:`photometric_stereo`): the Lambertian model
   ``I_k = rho max(0, n.l_k)`` fitted by least squares on each pixel's middle-ranked samples, then on the
   samples that fit, reweighted: shadows and highlights drop out. The colour helps against white
   highlights: where the photos keep it at full resolution a coloured pixel is fitted on its colour's
   distance from grey (the dichromatic model), where they keep it at half resolution (camera JPEGs) on
   its luminance, the colour telling which samples carry a highlight (:func:`highlights_by_colour`).
   Each photo's gain is taken out; near lights are fitted per pixel, their falloff taken out.
3. Heights (:func:`integrate_normals`): the least-squares surface whose slopes are the normals', by FFT
   on the mirrored slopes (Neumann boundaries), screened so that relief wider than the painting is left
   out (a flat canvas; ``keep_low_frequencies`` keeps it); normalised to [0, 1] with the height scale and
   midlevel kept.

Processing runs in tiles of rows (at most :data:`TILE_VALUES` samples at a time), so memory stays about
two 16-bit images per photo, not the photos in float.
"""

from __future__ import annotations

from .fit import Capture, Lighting, capture, highlights_by_colour, integrate_normals, photometric_stereo, without_bowl
from .folder import CAPTURE_FILES, capture_folder_contents, check_capture_folder, low_confidence_pixels, write_capture_folder
from .lights import CaptureInputs, capture_inputs, find_sphere, read_lp, sphere_lights, write_lp
from .photos import colour_subsampled, linear_light, linear_luminance, read_photo

__all__ = ["Capture", "capture", "Lighting", "highlights_by_colour", "CaptureInputs", "capture_inputs", "read_lp", "write_lp",
           "sphere_lights", "find_sphere", "photometric_stereo", "integrate_normals", "capture_folder_contents",
           "write_capture_folder", "check_capture_folder", "low_confidence_pixels", "CAPTURE_FILES", "linear_light",
           "linear_luminance", "read_photo", "colour_subsampled", "without_bowl"]
