"""The commands: each ``cmd_<name>(args)`` checks its outputs, calls the Python API and reports on
stderr; what it wrote goes to stdout, one path a line."""

from __future__ import annotations

import sys
import threading
import time
from pathlib import Path

from ..errors import InputError
from ..painter.params import PARAM_NAMES, PaintParams
from ..scene import Material
from .options import VIEW_DEFAULTS, _render_options


def _say(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _inputs(args) -> dict:
    """The files a command reads (painting, heightfield, settings, params), by role, for the outputs'
    check that none of them is overwritten."""
    from ..folder import input_paths

    roles = input_paths(getattr(args, "painting", None), getattr(args, "height", None))
    for attr, role in (("settings", "settings file"), ("params", "params file"), ("photo", "photo")):
        if getattr(args, attr, None):
            roles[role] = [Path(getattr(args, attr))]
    return roles


def _warning(command: str):
    """A function that says a warning of ``impasto command`` on stderr."""
    return lambda note: _say(f"impasto {command}: warning: {note}")


def _warn(command: str, inputs) -> None:
    say = _warning(command)
    for note in inputs.warnings:
        say(note)


def _scale_note(settings, inputs, given: bool) -> str:
    """``height scale S``, and where it came from when a painting folder's params.json gave it."""
    note = f"height scale {settings.height_scale:g}"
    if not given and inputs.height_scale_source and settings.height_scale == inputs.height_scale:
        note += f" from {inputs.height_scale_source}"
    return note


def _settings(args, inputs):
    """The settings a render, view or figures command asked for: a settings file (if any), then the
    height scale a painting folder records (unless given, on the command line or in the file), then the
    options on the command line."""
    from ..render import view_settings
    from ..settings_file import load_settings

    base = load_settings(args.settings, inputs.height_scale) if getattr(args, "settings", None) else None
    return view_settings(inputs, base, **_render_options(args))


def cmd_render(args) -> int:
    from ..folder import resolve_inputs
    from ..gl import Renderer
    from ..io import IMAGE_SUFFIXES, image_bytes
    from ..outputs import Outputs
    from ..settings_file import SETTINGS_SUFFIXES, settings_text

    t = time.perf_counter()
    with Outputs(inputs=_inputs(args)) as out:
        target = out.file(args.output, kinds=IMAGE_SUFFIXES)
        if args.save_settings:
            saved = out.file(args.save_settings, kinds=SETTINGS_SUFFIXES, what="settings file")
        inputs = resolve_inputs(args.painting, args.height)
        _warn("render", inputs)
        settings = _settings(args, inputs)
        renderer = Renderer(inputs.painting, inputs.height)
        try:
            img = renderer.render(settings)
            drawn = renderer.resolved(settings)  # what --save-settings records: it redraws this picture
        finally:
            renderer.release()
        out.write(target, image_bytes(img, target.suffix))
        if args.save_settings:
            out.write(saved, settings_text(saved, drawn))
    note = _scale_note(settings, inputs, args.height_scale is not None or bool(args.settings))
    _say(f"wrote {target} ({img.shape[1]}x{img.shape[0]}, {note}, {time.perf_counter() - t:.2f} s)")
    if args.save_settings:
        _say(f"wrote {saved}")
    return 0


def cmd_view(args) -> int:
    from ..folder import resolve_inputs
    from ..outputs import Outputs
    from ..settings_file import SETTINGS_SUFFIXES
    from ..viewer import Viewer

    with Outputs(inputs=_inputs(args)) as out:
        if args.screenshot:
            out.file(args.screenshot, kinds=(".png",), what="screenshot")
        if args.save_settings:
            out.file(args.save_settings, kinds=SETTINGS_SUFFIXES, what="settings file")
        inputs = resolve_inputs(args.painting, args.height)  # bad files end here, before any window opens
        _warn("view", inputs)
        if not args.settings:
            for name, value in VIEW_DEFAULTS.items():
                if getattr(args, name) is None:
                    setattr(args, name, value)  # a viewer starts in 3D, and without llvmpipe's costly multisampling
        settings = _settings(args, inputs)
        painted = args.height is None and Path(args.painting).is_dir()  # a folder: its strokes get a slider
        viewer = Viewer(inputs.painting, inputs.height, settings, size=args.window, frames=args.frames,
                        screenshot=args.screenshot, save_settings=args.save_settings, outputs=out, panel=not args.no_panel,
                        drag_grid=args.drag_grid or None, strokes=args.painting if painted else None,
                        title=f"impasto - {Path(args.painting).name}")
        frames = viewer.run()
    _say(f"impasto view: {frames} frames, {viewer.clock.frame_ms:.1f} ms a frame ({viewer.clock.fps:.1f} fps)")
    for path in (args.screenshot, args.save_settings):
        if path:
            print(path)
    return 0


def cmd_export(args) -> int:
    from ..export import export_gltf

    t = time.perf_counter()
    files = export_gltf(args.painting, args.height, args.output, grid=args.grid, height_scale=args.height_scale,
                        midlevel=args.midlevel, size_cm=args.size_cm, flat=args.flat, mesh=args.mesh,
                        normal_filter=args.normal_filter, material=Material(shininess=args.shininess), progress=_say)
    size = sum(f.stat().st_size for f in files)
    _say(f"wrote {len(files)} file(s), {size / 1e6:.1f} MB, in {time.perf_counter() - t:.2f} s")
    for f in files:
        print(f)
    return 0


def cmd_maps(args) -> int:
    from ..export import export_maps

    files = export_maps(args.painting, args.height, args.output, height_scale=args.height_scale, midlevel=args.midlevel,
                        normal_filter=args.normal_filter)
    for f in files:
        print(f)
    return 0


def cmd_web(args) -> int:
    from ..folder import resolve_inputs
    from ..web import write_page

    t = time.perf_counter()
    inputs = resolve_inputs(args.painting, args.height)
    _warn("web", inputs)
    settings = _settings(args, inputs)
    page = write_page(args.painting, args.height, args.output, settings=settings, quality=args.quality,
                      image_format=args.image_format, inputs=inputs)
    note = _scale_note(settings, inputs, args.height_scale is not None or bool(args.settings))
    _say(f"wrote {page.files[0]} ({page.weight / 1e6:.2f} MB in {len(page.files)} file(s), {note}, {time.perf_counter() - t:.2f} s)")
    return 0


def cmd_glsl(args) -> int:
    from ..gl.programs import glsl_library
    from ..outputs import write_file

    text = glsl_library()
    if not args.output:
        print(text, end="")
        return 0
    print(write_file(args.output, text))
    return 0


def cmd_capture(args) -> int:
    from ..capture import (
        CAPTURE_FILES,
        capture,
        capture_folder_contents,
        capture_inputs,
        check_capture_folder,
        low_confidence_pixels,
        write_lp,
    )
    from ..outputs import Outputs

    t = time.perf_counter()
    if args.light_positions and not args.lights:
        raise InputError("--light-positions says the --lights file gives positions: give the --lights file")
    given = capture_inputs(args.photos, args.lights, sphere=args.sphere, positions=args.light_positions)
    photos = given.photos
    inputs = {"photo": photos} | ({"lights file": [given.lights_file]} if given.lights_file else {})
    check_capture_folder(args.output, photos)
    with Outputs(inputs=inputs) as out:
        folder = out.folder(args.output, owned=CAPTURE_FILES)
        if args.lights_out:
            lights_out = out.file(args.lights_out, kinds=(".lp",), what="lights file")
        stages = {"read": "reading", "fit": "fitting rows", "albedo": "albedo"}

        def progress(stage, done, total):
            if sys.stderr.isatty() or done == total:
                end = "\n" if done == total or not sys.stderr.isatty() else ""
                print(f"\r{stages[stage]} {done}/{total}".ljust(40), end=end, file=sys.stderr, flush=True)

        _say(f"impasto capture: {len(photos)} photos, {given.lights_from(args.sphere)}")
        positions = given.lights if args.light_positions else None
        c = capture(photos, None if args.light_positions else given.lights, light_positions=positions, sphere=args.sphere,
                    dichromatic=args.dichromatic, progress=progress, keep_low_frequencies=args.keep_low_frequencies,
                    light_distance=args.light_distance)
        for note in c.warnings:
            _warning("capture")(note)
        how = given.lights_from(args.sphere, found=c.sphere if c.lights_from == "sphere found" else None)
        if c.lights_from == "sphere found":
            _say(f"impasto capture: {how} (x,y,r in pixels; if that is not the sphere, give --sphere X,Y,R or --lights)")
        files = capture_folder_contents(c, photos, height_scale=args.height_scale, lights_from=how)
        written = [out.write(folder / name, data) for name, data in files.items()]
        if args.lights_out:
            used = c.lights if c.light_positions is None else c.light_positions
            written.append(out.write(lights_out, write_lp(None, photos, used)))
    scale = args.height_scale if args.height_scale is not None else c.height_scale
    _say(f"captured {c.albedo.shape[1]}x{c.albedo.shape[0]} from {len(photos)} photos (height scale {scale:g}, "
         f"{low_confidence_pixels(c)} low-confidence pixels) in {time.perf_counter() - t:.1f} s")
    for f in written:
        print(f)
    return 0


def cmd_normals(args) -> int:
    from ..folder import HEIGHT_FILE, choose_height_scale, recorded_height_scale
    from ..heightfield import encode_normal_map, normals
    from ..io import png_bytes, read_height
    from ..outputs import Outputs

    source = Path(args.height)
    height_file = source / HEIGHT_FILE if source.is_dir() else source
    with Outputs(inputs={"heightfield": height_file}) as out:
        target = out.file(args.output, kinds=(".png",))
        if source.is_dir() and not height_file.exists():
            raise InputError(f"folder {str(source)!r} is not an impasto painting folder: it lacks {HEIGHT_FILE}")
        recorded, where = recorded_height_scale(height_file)
        scale = choose_height_scale(args.height_scale, recorded)
        n = normals(read_height(height_file), scale, args.normal_filter, aspect=args.aspect)
        out.write(target, png_bytes(encode_normal_map(n, args.convention, args.bits)))
    note = f"height scale {scale:g}" + (f" from {where}" if args.height_scale is None and where else "")
    _say(f"wrote {target} ({n.shape[1]}x{n.shape[0]}, {args.bits}-bit, {args.convention}, {note})")
    return 0


def cmd_animate(args) -> int:
    from ..animate import film_plan, film_size, output_kind, write_film
    from ..folder import resolve_inputs

    t = time.perf_counter()
    kind = output_kind(args.output)
    count, fps, record, hold = film_plan(args.motion, args.painting, args.height, args.frames, args.fps, args.seconds, args.hold)
    inputs = resolve_inputs(args.painting, args.height)
    _warn("animate", inputs)
    if args.motion == "orbit" and args.camera is None and not args.settings:
        args.camera = "oblique"  # a turntable of the straight-down view would only spin the picture
    settings = _settings(args, inputs)
    size = settings.size if settings.size is not None else (inputs.painting.shape[1], inputs.painting.shape[0])
    if film_size(size, kind) != size:
        _say(f"impasto animate: the size {size[0]}x{size[1]} is rounded to {film_size(size, kind)[0]}x"
             f"{film_size(size, kind)[1]} (the video codec needs even sizes)")
    bar = _FilmProgress()
    files = write_film(inputs, settings, args.motion, count, fps, args.output, progress=bar, record=record, hold=hold)
    bar.done()
    note = _scale_note(settings, inputs, args.height_scale is not None or bool(args.settings))
    _say(f"wrote {args.output} ({count + hold} frames at {fps:g} fps, {args.motion}, {note}, "
         f"{time.perf_counter() - t:.1f} s)")
    for f in files[:1] if kind != "folder" else files[:1] + files[-1:]:
        print(f)
    return 0


class _FilmProgress:
    """``[####    ] frame k/N, T s left`` on stderr (on a terminal; else a line every tenth); ``unit`` names
    what is counted."""

    def __init__(self, width: int = 24, unit: str = "frame"):
        self.width, self.tty, self.t0, self.last, self.unit = width, sys.stderr.isatty(), time.perf_counter(), -1, unit

    def __call__(self, done: int, total: int) -> None:
        spent = time.perf_counter() - self.t0
        left = spent / done * (total - done) if done else 0.0
        line = f"[{'#' * round(self.width * done / total):<{self.width}}] {self.unit} {done}/{total}, {left:.0f} s left"
        if self.tty:
            print("\r" + line.ljust(60), end="", file=sys.stderr, flush=True)
        elif done * 10 // total != self.last:
            self.last = done * 10 // total
            _say(line)

    def done(self) -> None:
        if self.tty:
            print(file=sys.stderr, flush=True)


def cmd_figures(args) -> int:
    from ..figures import make_figures

    files = make_figures(args.painting, args.height, args.output, panel_width=args.panel_width,
                         progress=lambda name: _say(f"rendering {name} ..."),
                         warn=_warning("figures"), inputs=_inputs(args),
                         **_render_options(args))
    for f in files:
        print(f)
    return 0


class PaintProgress:
    """The painting's progress on stderr: one line redrawn on a terminal; elsewhere (a log, a pipe) a line
    per layer and, while a layer takes long, a line every :attr:`every` seconds saying where it is."""

    STAGES = {"prepare": "blurring and finding directions", "trace": "tracing strokes", "strokes": "painting strokes"}

    def __init__(self, width: int = 24, every: float = 5.0, stream=None):
        self.width, self.every = width, every
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()
        self.t0 = self.last = time.perf_counter()
        self.state: tuple[str, dict] | None = None
        self.lock = threading.Lock()
        self.stop = threading.Event()
        self.beat = None if self.tty else threading.Thread(target=self._heartbeat, daemon=True)
        if self.beat is not None:
            self.beat.start()

    def _line(self, event: str, info: dict) -> str:
        layer, total, finished = info["layer"], info["layers"], event == "layer"
        bar = "#" * round(self.width * (layer - (0 if finished else 0.5)) / total)
        line = f"[{bar:<{self.width}}] layer {layer}/{total}  R={info['radius']:.3g}px  {info['strokes']} strokes"
        if finished:
            return line + f"  {info['seconds']:.2f} s"
        return line + f"  {self.STAGES[event]}"

    def __call__(self, event: str, info: dict) -> None:
        with self.lock:
            first, self.state = self.state is None, (event, info)
            line = self._line(event, info)
            if self.tty:
                print("\r" + line.ljust(80), end="\n" if event == "layer" else "", file=self.stream, flush=True)
            elif event == "layer" or first or time.perf_counter() - self.last >= self.every:
                self._print(line)  # (the heartbeat may wait for the GIL behind a long OpenGL call: say it here too)

    def _print(self, line: str) -> None:
        self.last = time.perf_counter()
        print(line + f"  ({self.last - self.t0:.0f} s in all)", file=self.stream, flush=True)

    def _heartbeat(self) -> None:
        while not self.stop.wait(0.5):
            with self.lock:
                if self.state is not None and time.perf_counter() - self.last >= self.every:
                    self._print(self._line(*self.state))

    def close(self) -> None:
        self.stop.set()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def _paint_params(args) -> PaintParams:
    from ..folder import paint_params_file
    from ..painter.params import style_params

    given = {k: getattr(args, k) for k in PARAM_NAMES if k not in ("style", "radii") and getattr(args, k, None) is not None}
    if args.radii is not None:
        given.update(args.radii)  # radii and their unit
    if args.params:
        return paint_params_file(args.params).replace(**given)
    return style_params(args.style, **given)


def _write_painting(result, folder, out, source: str, no_preview: bool) -> list[Path]:
    """Write the painting folder ``folder`` (registered in ``out``) of ``result``, with its preview.png unless
    ``no_preview``, saying so: what ``impasto paint`` and ``impasto repaint`` write."""
    from ..folder import write_painting_folder
    from ..render import preview_image

    _say(f"writing {folder}{'' if no_preview else ' (rendering preview.png)'} ...")
    preview = None if no_preview else lambda: preview_image(result.painting, result.height, result.height_scale)
    return write_painting_folder(result, folder, source=source, preview=preview, outputs=out)


def cmd_paint(args) -> int:
    from ..folder import FOLDER_FILES
    from ..outputs import Outputs
    from ..painter import paint

    params = _paint_params(args)
    t = time.perf_counter()
    with Outputs(inputs=_inputs(args)) as out:
        folder = out.folder(args.output, owned=FOLDER_FILES)  # checked before the painting, not after
        with PaintProgress() as bar:
            result = paint(args.photo, params=params, progress=bar)
        painted = time.perf_counter() - t
        files = _write_painting(result, folder, out, str(args.photo), args.no_preview)
    h, w = result.painting.shape[:2]
    _say(f"painted {w}x{h} with {result.stroke_count} strokes ({params.style}, seed {params.seed}) in {painted:.2f} s; "
         f"wrote {len(files)} files in {time.perf_counter() - t:.2f} s")
    for f in files:
        print(f)
    return 0


def cmd_repaint(args) -> int:
    from ..folder import FOLDER_FILES
    from ..outputs import Outputs
    from ..painter.replay import repaint

    t = time.perf_counter()
    with Outputs(inputs={"painting folder": [Path(args.folder) / name for name in FOLDER_FILES]}) as out:
        folder = out.folder(args.output, owned=FOLDER_FILES)  # checked before the painting, not after
        bar = _FilmProgress(unit="stroke")
        result = repaint(args.folder, args.scale, progress=bar)
        bar.done()
        painted = time.perf_counter() - t
        files = _write_painting(result, folder, out, f"{args.folder} repainted at scale {args.scale:g}", args.no_preview)
    h, w = result.painting.shape[:2]
    _say(f"repainted {w}x{h} with {result.stroke_count} strokes in {painted:.2f} s (brush textures: the same 256x64 texels "
         f"a stroke, magnified); wrote {len(files)} files in {time.perf_counter() - t:.2f} s")
    for f in files:
        print(f)
    return 0


def cmd_demo(args) -> int:
    from ..demo import DEMO_FILES, demo_contents
    from ..outputs import Outputs
    from ..samples import demo_photo_path

    with Outputs() as out:
        folder = out.folder(args.output, owned=DEMO_FILES)
        with PaintProgress() as bar:
            result, contents = demo_contents(progress=bar, say=_say)
        files = [out.write(folder / name, data) for name, data in contents.items()]
    print(f"impasto demo painted {demo_photo_path().name} with {result.stroke_count} strokes and wrote {len(files)} files "
          f"to {folder.resolve()}:")
    for f in files:
        print(f"  {f}")
    print(f"look at it in 3D: impasto view {folder}    (the viewer extra: pip install '.[viewer]' in impasto's folder)")
    print(f"or in a browser: open {folder / 'page.html'}")
    return 0


#: The handler of each command.
COMMANDS = {"paint": cmd_paint, "render": cmd_render, "view": cmd_view, "export": cmd_export, "maps": cmd_maps,
            "glsl": cmd_glsl, "normals": cmd_normals, "figures": cmd_figures, "animate": cmd_animate,
            "capture": cmd_capture, "demo": cmd_demo, "web": cmd_web, "repaint": cmd_repaint}
