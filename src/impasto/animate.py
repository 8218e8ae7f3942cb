"""Films of a painting: a light sweeping round it, the camera turning round it, its relief growing, or
the painting itself being painted again, stroke by stroke, as lit paint.

``frame_settings(base, motion, frames)`` says what each frame is (plain settings, no OpenGL);
``animate(...)`` renders them with one :class:`~impasto.gl.Renderer` (mesh, textures and programs made
once) and yields the frames, or writes them to a file:

======== ============================================================================================
suffix   written as
======== ============================================================================================
``.mp4`` H.264, yuv420p (browsers, phones), through imageio-ffmpeg (``pip install 'impasto[video]'``)
``.webm`` VP9, through imageio-ffmpeg
``.gif`` one palette for the whole film (Pillow), looping
a folder numbered PNGs ``frame_0000.png`` ... (no suffix)
======== ============================================================================================

``light`` and ``orbit`` turn a full circle in ``frames`` steps and loop seamlessly (the last frame is one
step before the first, not a copy of it); ``height`` grows the height scale from 0 to the given one and
back, ``s (1 - cos(2 pi k / frames)) / 2``; ``paint`` lays the strokes of an ``impasto paint`` folder down
again in their order (:func:`paint_schedule`: the same painted area a frame, a short rest at the end
of each layer), then holds the finished painting. Video frames are encoded by ffmpeg's own process while the
next frames render. Sizes are rounded down to even numbers for the video codecs (said on stderr by the CLI).
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any, Callable, Iterator

import numpy as np

from .errors import ImpastoError, InputError
from .scene import Light, RenderSettings, light_angles
from .validate import check_choice, check_number

__all__ = ["MOTIONS", "VIEW_MOTIONS", "PAINT_SECONDS", "PAINT_HOLD", "LAYER_PAUSE", "paint_schedule", "paint_film", "film_plan",
           "VIDEO_SUFFIXES", "frame_settings", "film_length", "animate", "render_film", "film_size",
           "write_film", "gif_bytes", "gif_durations", "output_kind", "VIDEO_COLOUR", "FILM_RANGES", "DEFAULT_SECONDS",
           "DEFAULT_FPS"]

MOTIONS = ("light", "orbit", "height", "paint")
#: The motions of a view (:func:`frame_settings`); ``paint`` changes the painting itself (:func:`paint_film`).
VIEW_MOTIONS = ("light", "orbit", "height")
#: A paint film's default seconds of painting, and of the finished painting held after them.
PAINT_SECONDS, PAINT_HOLD = 10.0, 2.0
#: Seconds a paint film rests at the end of each layer but the last (the change of brush is seen).
LAYER_PAUSE = 0.25
VIDEO_SUFFIXES = (".mp4", ".webm", ".gif")
#: The most pixels, all frames together, of a GIF film (held in memory at a byte a pixel until written).
MAX_GIF_PIXELS = 2_000_000_000
#: The colour of every video impasto writes, as ffmpeg's frame parameters: BT.709 matrix and primaries
#: (those of sRGB), the sRGB transfer curve, limited range. The frames are converted so and tagged so.
VIDEO_COLOUR = {"colorspace": "bt709", "color_primaries": "bt709", "color_trc": "iec61966-2-1", "range": "tv"}
_CODECS = {".mp4": ("libx264", "yuv420p"), ".webm": ("libvpx-vp9", "yuv420p")}
_FRAME = "frame_{:04d}.png"
_FRAME_NAME = re.compile(r"^frame_\d{4,}\.png$")
#: At most this many PNG frames are encoded at once (one a core).
_ENCODERS = 8
_INSTALL = "writing .mp4 and .webm needs imageio-ffmpeg: pip install 'impasto[video]' (or write .gif or a folder of PNGs)"


#: A film's length and rate: the bounds of each (keyword bounds for :func:`impasto.validate.check_number`),
#: and the defaults. The command line and the viewer's record button take them from here.
FILM_RANGES: dict[str, dict[str, Any]] = {"frames": dict(minimum=1, maximum=100_000, integer=True), "fps": dict(minimum=1, maximum=120),
               "seconds": dict(minimum=0, exclusive_minimum=True, maximum=3600)}
DEFAULT_SECONDS, DEFAULT_FPS = 4.0, 24.0


def film_length(frames: int | None = None, fps: float = DEFAULT_FPS, seconds: float | None = None) -> tuple[int, float]:
    """(frames, fps) from ``frames`` or ``seconds`` (default :data:`DEFAULT_SECONDS`) at ``fps``, within
    :data:`FILM_RANGES`."""
    fps = check_number("fps", fps, **FILM_RANGES["fps"])
    if frames is not None and seconds is not None:
        raise InputError("give frames or seconds, not both")
    if frames is None:
        seconds = DEFAULT_SECONDS if seconds is None else check_number("seconds", seconds, **FILM_RANGES["seconds"])
        frames = max(1, int(round(seconds * fps)))
    frames = int(check_number("frames", frames, **FILM_RANGES["frames"]))
    return frames, fps


def frame_settings(base: RenderSettings, motion: str, frames: int) -> list[RenderSettings]:
    """The settings of each of ``frames`` frames of ``motion`` starting from ``base``.

    ``light``: a directional light at the base light's elevation, its azimuth turning by 360 / frames a
    frame from the base light's (a point light's is seen from the painting's centre); ``orbit``: the
    camera's azimuth turning the same way at its elevation, distance and zoom; ``height``: the height
    scale ``s (1 - cos(2 pi k / frames)) / 2`` for the base scale ``s``.
    """
    check_choice("motion", motion, VIEW_MOTIONS)
    frames = int(check_number("frames", frames, minimum=1, integer=True))
    out = []
    if motion == "light":
        az, el = light_angles(base.light)
        for k in range(frames):
            out.append(base.replace(light=Light.raking((az + 360.0 * k / frames) % 360.0, el)))
    elif motion == "orbit":
        cam = base.camera
        az = cam.resolved().azimuth
        for k in range(frames):
            out.append(base.replace(camera=cam.replace(azimuth=(az + 360.0 * k / frames + 180.0) % 360.0 - 180.0)))
    else:
        s = base.height_scale
        for k in range(frames):
            out.append(base.replace(height_scale=s * (1.0 - math.cos(2.0 * math.pi * k / frames)) / 2.0))
    return out


def film_size(size: tuple[int, int], suffix: str) -> tuple[int, int]:
    """The frame size a film of ``suffix`` is written at: even width and height for the video codecs."""
    if suffix in _CODECS:
        return max(2, size[0] // 2 * 2), max(2, size[1] // 2 * 2)
    return size


def render_film(renderer, settings: list[RenderSettings]) -> Iterator[np.ndarray]:
    """Each frame of ``settings`` rendered by ``renderer`` (one renderer: its mesh, textures and programs
    are made once), uint8 (H, W, 3) sRGB. A renderer that marches its shadows uses the horizon map for the
    whole film when marching every frame's light would cost more
    (:meth:`~impasto.gl.relief.ReliefPasses.horizons_pay_for`), and marches again after it."""
    previous = renderer.horizons
    if previous is False and renderer.relief.horizons_pay_for(settings):
        renderer.horizons = True  # one method for the whole film: the horizon map, where marching costs more
    try:
        for s in settings:
            yield renderer.render(s)
    finally:
        renderer.horizons = previous


def paint_schedule(batches, frames: int, pause: int = 0) -> list[int]:
    """How many strokes each of ``frames`` frames shows, laying ``batches`` (a painting's
    :class:`~impasto.painter.record.Batch` es) down again: the same painted area a frame (a stroke's area is
    its length plus its caps times its width), so the few large first strokes do not flash by and the
    thousands of small last ones do not drag; each layer but the last gets a frame that shows it done,
    held ``pause`` frames more. The last frame shows every stroke."""
    frames = int(check_number("frames", frames, minimum=1, integer=True))
    areas: list[np.ndarray] = []
    ends: list[tuple[int, int]] = []  # (layer, strokes down at its end)
    for b in batches:
        p, r = b.strokes.points.astype(np.float64), b.strokes.radius
        length = np.linalg.norm(np.diff(p, axis=1), axis=2).sum(axis=1)  # (padding repeats the last point: 0)
        areas.append(2.0 * r * (length + 2.0 * r))
        if ends and ends[-1][0] == b.layer:
            ends[-1] = (b.layer, ends[-1][1] + len(b))
        else:
            ends.append((b.layer, (ends[-1][1] if ends else 0) + len(b)))
    area = np.cumsum(np.concatenate(areas)) if areas else np.zeros(0)
    total = len(area)
    if total == 0:
        return [0] * frames
    layer_ends = [e for _, e in ends[:-1]]
    if frames - (pause + 1) * len(layer_ends) < 1:
        pause = 0  # too short a film to rest
    if frames - len(layer_ends) < 1:
        layer_ends = []  # too short to show each layer done
    moving = frames - (pause + 1) * len(layer_ends)
    counts = np.minimum(np.searchsorted(area, area[-1] * np.arange(1, moving + 1) / moving) + 1, total).tolist()
    counts[-1] = total
    out: list[int] = []
    pending = list(layer_ends)
    for n in counts:
        while pending and n > pending[0]:
            out += [pending.pop(0)] * (pause + 1)  # a frame of the layer done, and its rest
        out.append(n)
    return out


def paint_film(renderer, replay, settings: RenderSettings, schedule: list[int]) -> Iterator[np.ndarray]:
    """The frames of a painting laid down again: for each count of ``schedule`` the strokes of ``replay``
    (a :class:`~impasto.painter.replay.Replay`) up to it, rendered by ``renderer`` with ``settings`` at the
    finished painting's height scale (the paint is as high as it will be when dry). The strokes are
    laid once, onto one canvas, as the film goes; a count that repeats repeats its frame."""
    last, frame = -1, np.zeros((0, 0, 3), np.uint8)
    for n in schedule:
        if n != last:
            replay.advance(n)
            renderer.set_surface(*replay.surface())
            frame, last = renderer.render(settings), n
        yield frame


def animate(painting, height=None, *, motion: str = "light", frames: int | None = None, fps: float = 24.0,
            seconds: float | None = None, hold: float | None = None, settings: RenderSettings | None = None, out=None,
            progress: Callable[[int, int], None] | None = None, **options):
    """A film of the painting: the frames as arrays (a generator) or, given ``out``, written there.

    Parameters
    ----------
    painting, height : as for :func:`impasto.render` (a painting folder gives its height scale)
    motion : ``light``, ``orbit`` or ``height`` (:func:`frame_settings`), or ``paint``: the strokes of the
        ``impasto paint`` folder ``painting`` laid down again (:func:`paint_film`)
    frames, fps, seconds : the film's length (:func:`film_length`; default 4 s at 24 fps); for ``paint`` the
        length of the painting (default :data:`PAINT_SECONDS`), after which ``hold`` seconds (default
        :data:`PAINT_HOLD`) show the finished painting
    settings, **options : the view the motion starts from, as for :func:`impasto.render`
    out : a ``.mp4``, ``.webm`` or ``.gif`` file, or a folder for PNG frames; None: yield the frames
    progress : called with (frames done, frames in all) while writing

    Returns the generator of frames, or (with ``out``) the files written.
    """
    from .folder import resolve_inputs
    from .render import view_settings

    count, fps, record, hold_frames = film_plan(motion, painting, height, frames, fps, seconds, hold)
    inputs = resolve_inputs(painting, height)
    base = view_settings(inputs, settings, **options)
    if out is None:
        return _frames(inputs, base, motion, count, fps, record, hold_frames)
    return write_film(inputs, base, motion, count, fps, out, progress=progress, record=record, hold=hold_frames)


def film_plan(motion: str, painting, height, frames: int | None, fps: float, seconds: float | None, hold: float | None,
              *, record=None):
    """What a film of ``motion`` is: ``(frames, fps, record, hold frames)``. For ``paint``: the painting folder's
    stroke record (:func:`impasto.painter.replay.read_record`, or ``record`` where it is read already),
    ``frames`` or ``seconds`` (default :data:`PAINT_SECONDS`) of painting, and ``hold`` seconds (default
    :data:`PAINT_HOLD`) after; for the other motions no record and no hold (giving one is an error)."""
    check_choice("motion", motion, MOTIONS)
    if motion != "paint":
        if hold is not None:
            raise InputError("hold is for the paint motion (the finished painting held at the end)")
        return (*film_length(frames, fps, seconds), None, 0)
    from .painter.replay import read_record

    if height is not None:
        raise InputError("the paint motion takes a painting folder alone (its strokes.json), not a painting and a height")
    count, fps = film_length(frames, fps, PAINT_SECONDS if frames is None and seconds is None else seconds)
    hold = PAINT_HOLD if hold is None else check_number("hold", hold, minimum=0, maximum=FILM_RANGES["seconds"]["maximum"])
    return count, fps, read_record(painting) if record is None else record, int(round(hold * fps))


def _frames(inputs, base, motion, count, fps, record, hold_frames):
    from .gl import Renderer

    renderer = Renderer(inputs.painting, inputs.height)
    try:
        yield from _film(renderer, base, motion, count, record, _schedule(motion, count, record, hold_frames, fps))
    finally:
        renderer.release()


def _schedule(motion: str, count: int, record, hold_frames: int, fps: float) -> list[int] | None:
    """A paint film's strokes a frame (:func:`paint_schedule`, then the hold); None for the other motions."""
    if motion != "paint":
        return None
    schedule = paint_schedule(record.batches, count, int(round(LAYER_PAUSE * fps)))
    return schedule + [schedule[-1]] * hold_frames


def _film(renderer, base: RenderSettings, motion: str, count: int, record, schedule) -> Iterator[np.ndarray]:
    """The frames of the film."""
    if schedule is None:
        yield from render_film(renderer, frame_settings(base, motion, count))
        return
    from .painter.replay import Replay

    with Replay(record, ctx=renderer.ctx) as replay:  # (the renderer's context: a viewer's window has its own)
        yield from paint_film(renderer, replay, base, schedule)


def output_kind(out) -> str:
    """``.mp4``, ``.webm``, ``.gif``, or ``folder`` (:func:`impasto.outputs.names_folder`: a name ending in
    ``/``, an existing folder, or a name without a suffix)."""
    from .outputs import names_folder

    path = Path(out)
    suffix = path.suffix.lower()
    if names_folder(out):
        return "folder"
    if suffix not in VIDEO_SUFFIXES:
        raise InputError(f"film {str(path)!r} must end in {', '.join(VIDEO_SUFFIXES)}, or be a folder for PNG frames; "
                         f"got {path.suffix!r}")
    return suffix


def _ffmpeg():
    try:
        import imageio_ffmpeg
    except ImportError:
        raise ImpastoError(_INSTALL) from None
    return imageio_ffmpeg


def write_film(inputs, base: RenderSettings, motion: str, count: int, fps: float, out, *, renderer=None,
               progress=None, record=None, hold: int = 0) -> list[Path]:
    """Render and write the film; returns the files written. Everything is checked before the first frame
    and written through :class:`~impasto.outputs.Outputs` (a stopped film leaves nothing). A ``paint`` film
    takes the folder's ``record`` (:func:`impasto.painter.replay.read_record`) and ``hold`` frames more."""
    from .gl import Renderer
    from .outputs import Outputs

    kind = output_kind(out)
    if kind in _CODECS:
        _ffmpeg()  # a missing extra is said before any frame is drawn
    if renderer is not None:
        size = renderer.output_size(base)
    else:
        size = base.size if base.size is not None else (inputs.painting.shape[1], inputs.painting.shape[0])
    size = film_size(size, kind)
    base = base.replace(size=size)
    if motion == "paint" and record is None:
        raise InputError("a paint film needs the painting folder's record of its strokes")
    if record is not None and inputs is not None:  # (the viewer's renderer holds the folder's own: inputs None)
        _check_record_size(inputs, record)
    schedule = _schedule(motion, count, record, hold, fps)
    count = count if schedule is None else len(schedule)
    if kind == ".gif" and count * size[0] * size[1] > MAX_GIF_PIXELS:
        raise InputError(f"a GIF holds every frame in memory until it is written: {count} frames of {size[0]}x{size[1]} are "
                         f"{count * size[0] * size[1] / 1e9:.1f} GB, over the {MAX_GIF_PIXELS / 1e9:g} GB a GIF may take; "
                         "write .mp4 or .webm, or a folder of PNG frames, or give fewer --frames or a smaller --size")
    outputs = Outputs()
    try:
        if kind == "folder":
            folder = Path(out)
            stale = {p.name for p in folder.glob("frame_*.png") if _FRAME_NAME.match(p.name)} if folder.is_dir() else set()
            names = [_FRAME.format(k) for k in range(count)]
            outputs.folder(folder, owned=set(names) | stale)  # frames of an earlier, longer film go too
        else:
            outputs.file(out, kinds=(kind,), what="film")
        made = renderer is None
        renderer = Renderer(inputs.painting, inputs.height) if made else renderer
        try:
            films = _film(renderer, base, motion, count, record, schedule)
            files = _write(kind, films, out, fps, size, count, outputs, progress)
        finally:
            if made:
                renderer.release()
    except BaseException:
        outputs.abort()
        raise
    outputs.commit()
    return files


def _check_record_size(inputs, record) -> None:
    """A paint film lays its strokes at the size its record says, and renders them on the folder's painting
    and heightfield: all three must agree, or the error names the files that do not."""
    w, h = record.size
    for name, shape in ((inputs.painting_name, inputs.painting.shape), (inputs.height_name, inputs.height.shape)):
        if (shape[1], shape[0]) != (w, h):
            raise InputError(f"{name!r} is {shape[1]}x{shape[0]}, but the strokes (strokes.json and params.json beside it) "
                             f"are of a {w}x{h} painting: the folder's files do not belong together; paint it again")


def _write(kind, films, out, fps, size, count, outputs, progress) -> list[Path]:
    from .io import png_bytes

    def tick(k):
        if progress is not None:
            progress(k, count)

    if kind == "folder":
        # frames are encoded on workers, one a core (Pillow's encoder lets go of the interpreter), while
        # the next ones render, as many ahead as there are workers, and written here in order
        import concurrent.futures
        import os
        from collections import deque

        files: list[Path] = []
        pending: deque = deque()
        workers = max(1, min(os.cpu_count() or 1, _ENCODERS))

        def write_done(keep: int) -> None:
            while len(pending) > keep:
                k, encoded = pending.popleft()
                files.append(outputs.write(Path(out) / _FRAME.format(k), encoded.result()))
                tick(k + 1)

        with concurrent.futures.ThreadPoolExecutor(max_workers=workers) as pool:
            for k, frame in enumerate(films):
                pending.append((k, pool.submit(png_bytes, frame, compress_level=3)))
                write_done(workers)
            write_done(0)
        return files
    if kind == ".gif":
        return [outputs.write(out, gif_bytes(films, fps, tick))]
    ffmpeg = _ffmpeg()
    codec, pix_fmt = _CODECS[kind]
    target = outputs.staging(out)
    target.parent.mkdir(parents=True, exist_ok=True)
    # frames are sRGB: converted to YUV by the BT.709 matrix in limited range, and tagged so (matrix, range,
    # primaries, transfer), so that players do not guess (ffmpeg's default is BT.601, untagged)
    tags = ":".join(f"{k}={v}" for k, v in VIDEO_COLOUR.items())
    scale = f"scale=out_color_matrix={VIDEO_COLOUR['colorspace']}:out_range={VIDEO_COLOUR['range']}"
    params = ["-f", "mp4" if kind == ".mp4" else "webm", "-vf", f"{scale},setparams={tags}"]
    if kind == ".mp4":
        params += ["-movflags", "+faststart", "-preset", "superfast"]
    writer = ffmpeg.write_frames(str(target), size, fps=fps, codec=codec, pix_fmt_out=pix_fmt, quality=None,
                                 macro_block_size=2, output_params=params + (["-crf", "18"] if kind == ".mp4" else
                                                                             ["-crf", "30", "-b:v", "0"]),
                                 ffmpeg_log_level="error")
    writer.send(None)  # start ffmpeg: it encodes in its own process while the next frames render
    try:
        for k, frame in enumerate(films):
            writer.send(np.ascontiguousarray(frame))
            tick(k + 1)
    except BaseException:
        writer.close()
        raise
    writer.close()
    return [outputs.written(out)]


def gif_bytes(films, fps: float, tick=None) -> bytes:
    """A looping GIF of the frames ``films`` (uint8 (H, W, 3) arrays) at ``fps``, with one palette chosen
    from the whole film (frames sampled evenly); ``tick(k)`` is called as frame k arrives."""
    import io

    from PIL import Image

    frames = []
    for k, frame in enumerate(films):
        frames.append(frame)
        if tick is not None:
            tick(k + 1)
    picks = frames[:: max(1, len(frames) // 16)]
    h, w = frames[0].shape[:2]
    step = max(1, int(math.ceil(math.sqrt(len(picks) * w * h / 1_000_000))))  # the mosaic stays about a megapixel
    mosaic = Image.fromarray(np.concatenate([f[::step, ::step] for f in picks], axis=0))
    palette = mosaic.quantize(colors=256, method=Image.Quantize.MEDIANCUT)
    images = [Image.fromarray(f).quantize(palette=palette, dither=Image.Dither.NONE) for f in frames]
    buf = io.BytesIO()
    images[0].save(buf, format="GIF", save_all=True, append_images=images[1:], loop=0,
                   duration=gif_durations(len(images), fps), optimize=False, disposal=1)
    return buf.getvalue()


def gif_durations(count: int, fps: float) -> list[int]:
    """Each frame's delay in milliseconds, whole hundredths of a second (all a GIF can say), chosen so that
    frame k starts at the hundredth nearest ``k / fps``: 24 frames/s alternate 40 and 50 ms and play at 24,
    where 40 ms each would play at 25."""
    starts = [round(100.0 * k / fps) for k in range(count + 1)]
    return [10 * (b - a) for a, b in zip(starts, starts[1:])]
