"""Real paintings in: normals, albedo and relief from photos taken from one camera under moving light
(photometric stereo), written as a painting folder that every impasto command takes.

Conventions (docs/DESIGN.md): the painting is 1 unit tall, x to the right, y up, z out of it towards the
camera, which looks straight at it (orthographic: the lights are far, the camera is far). A light
direction points towards the light. Photos are decoded from sRGB to linear light (16-bit and float kept).

1. Lights: from an ``.lp`` file (RTI tools' format: the count, then ``name x y z`` per image; directions
   towards the light, y up) or from the highlight on a shiny sphere in the photos (:func:`sphere_lights`),
   whose circle is given or found (:func:`find_sphere`).
2. Normals and albedo per pixel (:func:`photometric_stereo`): the Lambertian model ``I_k = rho max(0, n.l_k)``
   fitted by weighted least squares on each pixel's samples, leaving out the ones real captures spoil:
   dark ones (cast and attached shadows), the brightest (highlights on varnish) and saturated ones; then
   reweighted by the residuals once. A coloured pixel is fitted on its colour's distance from grey,
   which white highlights leave unchanged (the dichromatic model: highlights on paint and varnish have
   the light's colour), a grey one on its luminance. A pixel with fewer than 3 good samples, or whose lights are nearly
   coplanar, gets confidence 0 and the flat normal.
3. Heights (:func:`integrate_normals`): the least-squares surface whose slopes are the normals'
   (Frankot-Chellappa on the even, mirrored extension of the slopes: a Poisson solve with Neumann
   boundaries, by FFT), in object units; normalised to [0, 1] with the height scale and midlevel kept.

Processing runs in tiles of rows (at most :data:`TILE_VALUES` samples at a time), so memory stays about
two 16-bit images per photo (luminance, distance from grey), not the photos in float.
"""

from __future__ import annotations

from .fit import Capture, capture, integrate_normals, photometric_stereo
from .folder import CAPTURE_FILES, capture_folder_contents, low_confidence_pixels, write_capture_folder
from .lights import CaptureInputs, capture_inputs, find_sphere, read_lp, sphere_lights, write_lp
from .photos import linear_light, linear_luminance, read_photo

__all__ = ["Capture", "capture", "CaptureInputs", "capture_inputs", "read_lp", "write_lp", "sphere_lights", "find_sphere",
           "photometric_stereo", "integrate_normals", "capture_folder_contents", "write_capture_folder", "low_confidence_pixels",
           "CAPTURE_FILES", "linear_light", "linear_luminance", "read_photo"]
