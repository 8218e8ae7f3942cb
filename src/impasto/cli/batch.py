"""``impasto batch``: one impasto command per input, run by Dask workers on this machine or a cluster.

A part of the command line (it runs the commands as they are typed, a manifest's columns becoming each
item's options), so it lives in :mod:`impasto.cli` and the library below knows nothing of it.

Each item runs the single command (``impasto paint``, ``render``, ``export`` or ``animate``) in a worker
process, into a hidden staging folder beside its final one, then the ``then`` steps on the result, and
the folder ``OUT/<name>`` appears whole by one rename, with ``batch.json`` saying what made it. A rerun
skips the items whose folder says the same job, input (its size and time) and impasto version, and redoes
the rest; ``OUT/manifest.jsonl`` has one line per
item (input, name, status done / failed / skipped, seconds, worker, error). A failed item never stops the
batch. Workers are processes with one thread each, so each holds its own EGL context, made in the worker
(Dask starts its workers by spawning, never by forking a process that has OpenGL).

``then`` steps, after the job, on its folder:

============== ================================================================
``render:CAM`` ``impasto render`` of the folder with ``--camera CAM`` -> ``render_CAM.png``
``export:glb`` ``impasto export`` -> ``painting.glb`` (or ``gltf``: ``painting.gltf`` and its files)
``animate:M``  ``impasto animate --motion M`` at 360 px wide, 2 s at 12 fps -> ``M.gif`` (``paint``:
               the painting laid down again from its strokes, then held 2 s: a ``paint`` job's folder)
``web[:CAM]``  ``impasto web`` of the folder (with ``--camera CAM``) -> ``page.html``
============== ================================================================

Needs the ``batch`` extra: ``pip install 'impasto[batch]'`` (dask, distributed).
"""

from __future__ import annotations

import csv
import glob
import hashlib
import io
import json
import os
import socket
import time
from pathlib import Path

from ..animate import MOTIONS
from ..errors import ImpastoError, InputError
from ..folder import HEIGHT_FILE, PAINTING_FILE, PARAMS_FILE, is_painting_folder
from ..io import IMAGE_SUFFIXES, read_text_file
from ..outputs import clean_leftovers, remove_tree, replace_folder, write_file
from .commands import _say

__all__ = ["JOBS", "items_from", "run", "run_item", "MANIFEST"]

JOBS = ("paint", "render", "export", "animate")
MANIFEST = "manifest.jsonl"
_MARK = "batch.json"
#: Items' staging folders in OUT are named ``.impasto-batch-<pid>-<name>``.
_STAGING = ".impasto-batch-"
_INSTALL = "impasto batch needs dask and distributed: pip install 'impasto[batch]'"
_STEPS = {"render": "render:CAMERA", "export": "export:glb|gltf", "animate": "animate:" + "|".join(MOTIONS), "web": "web[:CAMERA]"}


def _dask():
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise ImpastoError(_INSTALL) from None
    return distributed


#: Options of a job that a manifest column or a batch's own command line may not give: the job's output
#: is the batch's to choose (inside OUT), and so is every other file an item writes.
_OUTPUT_OPTIONS = ("output", "save_settings", "help")


def _job_options(job: str) -> dict[str, bool]:
    """The options an item of ``job`` takes, by name as a manifest column spells it (``height_scale``), and
    whether each is a flag (takes no value)."""
    from .parser import build_parser, command_parser

    actions = command_parser(build_parser(), job)._actions
    return {a.dest: a.nargs == 0 for a in actions if a.option_strings and a.dest not in _OUTPUT_OPTIONS}


def _refused_option(job: str, name: str, where: str, known) -> InputError:
    import difflib

    if name.replace("-", "_") in _OUTPUT_OPTIONS:
        return InputError(f"{where}: {name!r} is not an item's option: a batch writes each item into OUT/<name>, and nowhere else")
    near = difflib.get_close_matches(name.strip("-").replace("-", "_"), list(known), n=1)
    spelt = (lambda k: "--" + k.replace("_", "-")) if name.startswith("--") else (lambda k: k)  # as the user writes it
    hint = f"; did you mean {spelt(near[0])!r}?" if near else f" (see impasto {job} --help)"
    return InputError(f"{where}: {name!r} is not an option of impasto {job}{hint}")


def _options(extra: dict, job: str, known: dict[str, bool], where: str) -> list[str]:
    """Per-item options (a manifest's columns, a mapping) as command-line options of ``job``: each column an
    option of the job that writes no file (an item's outputs stay inside OUT), a flag's value yes or no."""
    argv = []
    for key, value in extra.items():
        name = str(key).strip().lstrip("-").replace("-", "_")
        if name not in known:
            raise _refused_option(job, str(key), where, known)
        if value is None or value == "":
            continue
        if known[name]:  # a flag: --no-preview, --flat
            text = str(value).strip().lower()
            if text not in ("1", "true", "yes", "0", "false", "no"):
                raise InputError(f"{where}: {key!r} is a flag; give yes or no, got {value!r}")
            if text in ("1", "true", "yes"):
                argv.append(f"--{name.replace('_', '-')}")
            continue
        if isinstance(value, (dict, list)):
            raise InputError(f"{where}: {key!r} must be one value; got {type(value).__name__}")
        argv.append(f"--{name.replace('_', '-')}={value}")  # one argument: a value such as -1,0,1 is not an option
    return argv


def _check_typed_options(job: str, options, known: dict[str, bool]) -> None:
    """The options typed after the batch's own, which go to every item: the job's, writing no file."""
    for word in options:
        text = str(word)
        if text.startswith("--"):
            name = text[2:].partition("=")[0]
            if name.replace("-", "_") not in known:
                raise _refused_option(job, text.partition("=")[0], "the options for every item", known)


def _as_argument(path: Path) -> str:
    """A path as a command line's positional argument: a name such as ``-rf.png`` is not an option."""
    text = str(path)
    return os.path.join(".", text) if text.startswith("-") else text


def _read_manifest(path: Path) -> list[tuple[int, dict]]:
    """The rows of a ``.csv`` or ``.jsonl`` manifest, with their line numbers; every failure names the file
    and the line."""
    name = f"manifest {str(path)!r}"
    text = read_text_file(path, "manifest")
    rows: list[tuple[int, dict]] = []
    if path.suffix.lower() == ".jsonl":
        for k, line in enumerate(text.splitlines(), 1):
            if not line.strip():
                continue
            try:
                row = json.loads(line)
            except (ValueError, RecursionError) as exc:
                raise InputError(f"{name} line {k} is not valid JSON: {getattr(exc, 'msg', exc)}") from None
            if not isinstance(row, dict):
                raise InputError(f"{name} line {k} must be an object with a \"path\"; got {type(row).__name__}")
            rows.append((k, row))
    else:
        try:
            rows = list(enumerate(csv.DictReader(io.StringIO(text, newline="")), 2))
        except csv.Error as exc:
            raise InputError(f"{name} is not valid CSV: {exc}") from None
        for k, row in rows:
            if None in row:
                raise InputError(f"{name} line {k} has more values than the header has columns")
    for k, row in rows:
        value = row.get("path")
        if not isinstance(value, str) or not value:
            raise InputError(f"{name} line {k} has no \"path\" (a file name)")
    return rows


def _check_steps(job: str, then) -> None:
    from ..scene import CAMERA_PRESETS

    for step in then:
        kind, _, arg = str(step).partition(":")
        ok = kind in _STEPS and (arg or kind == "web")
        if kind == "animate":
            ok = ok and arg in MOTIONS
        elif kind in ("render", "web") and arg:
            ok = ok and arg in CAMERA_PRESETS
        elif kind == "export":
            ok = ok and arg in ("glb", "gltf")
        if not ok:
            cameras = "|".join(CAMERA_PRESETS)
            raise InputError(f"--then must be one of {', '.join(_STEPS.values())} (CAMERA: {cameras}); got {step!r}")
    if then and job != "paint":
        raise InputError(f"--then runs on the painting folder a paint job makes; --job {job} makes no painting folder "
                         f"(give the steps as --job, or use --job paint)")


def items_from(inputs, job: str = "paint", options=(), then=()) -> list[dict]:
    """The batch's items: photos, folders, globs, or ``.csv`` / ``.jsonl`` manifests (a ``path`` column or
    key, and per-item options: each an option of the job that writes no file). Each item: its input, a
    unique and stable name, and the argv of its job. Everything is checked here, before any work: a name
    that is not there, a manifest's bad line or column, a folder without photos, a ``--then`` step.

    Inputs that are not the job's (a file that is no image for ``paint``, anything but a painting folder
    for the others: an earlier batch's ``manifest.jsonl`` in ``OUT/*``) come last, as rows of status
    ``ignored`` with a ``note`` saying why, and are not run."""
    if job not in JOBS:
        raise InputError(f"--job must be one of {', '.join(JOBS)}; got {job!r}")
    _check_steps(job, then)
    known = _job_options(job)
    _check_typed_options(job, options, known)
    found: list[tuple[Path, list[str]]] = []
    ignored: list[dict] = []

    def take(path: Path) -> None:
        why = _not_an_input(path, job)
        if why:
            ignored.append({"input": str(path), "status": "ignored", "note": why})
        else:
            found.append((path, []))

    for raw in inputs:
        text = str(raw)
        path = Path(text)
        if any(c in text for c in "*?["):
            matches = sorted(Path(m) for m in glob.glob(text))
            if not matches:
                raise InputError(f"{text!r} matches no file")
            for m in matches:
                take(m)
        elif path.suffix.lower() in (".jsonl", ".csv"):
            for k, row in _read_manifest(path):
                source = path.parent / row.pop("path")
                if not source.exists():
                    raise InputError(f"manifest {text!r} line {k}: {str(source)!r} does not exist")
                found.append((source, _options(row, job, known, f"manifest {text!r} line {k}")))
        elif path.is_dir() and job == "paint":
            photos = [p for p in sorted(path.iterdir()) if p.suffix.lower() in IMAGE_SUFFIXES and p.is_file()]
            if not photos:
                raise InputError(f"folder {text!r} holds no photos ({', '.join(IMAGE_SUFFIXES)})")
            found += [(p, []) for p in photos]
        elif path.exists():
            take(path)
        else:
            raise InputError(f"input {text!r} does not exist")
    if not found:
        raise InputError(f"no inputs of impasto {job} among {', '.join(repr(str(i)) for i in inputs)}"
                         + "".join(f"; {r['input']}: {r['note']}" for r in ignored[:3]))
    stems: dict[str, int] = {}
    for p, _ in found:
        stems[p.stem] = stems.get(p.stem, 0) + 1
    items = []
    for p, extra in found:
        name = p.stem if stems[p.stem] == 1 else f"{p.stem}-{hashlib.sha1(str(p.resolve()).encode()).hexdigest()[:6]}"
        argv = [job, _as_argument(p)] + extra + [str(o) for o in options]
        items.append({"input": str(p), "name": name, "argv": argv, "then": [str(t) for t in then]})
    return items + ignored


def _check_outputs(items: list[dict], out: Path) -> None:
    """Refuse, before any work, an item whose folder ``OUT/<name>`` is its own input or holds it (``batch
    'out/*' -o out``: replacing it would delete the input), and an OUT that is not a folder."""
    if out.exists() and not out.is_dir():
        raise InputError(f"-o {str(out)!r} exists and is not a folder; a batch writes a folder")
    for item in items:
        source = os.path.realpath(item["input"])
        final = os.path.realpath(out / item["name"])
        if source == final or source.startswith(final.rstrip(os.sep) + os.sep):
            raise InputError(f"item {item['name']!r}: its folder {str(out / item['name'])!r} would replace its input "
                             f"{item['input']!r}; choose another -o")


def _not_an_input(path: Path, job: str) -> str | None:
    """Why ``path`` (which exists) is no input of ``job``, or None: ``paint`` takes images, the other
    jobs painting folders (an earlier batch's ``OUT/*`` holds its manifest and such beside them)."""
    if job != "paint":
        return None if is_painting_folder(path) else "not a painting folder"
    if path.is_dir():
        return "a folder, not a photo (name the folder itself to paint the photos in it)"
    return None if path.suffix.lower() in IMAGE_SUFFIXES else "not an image"


def _step_argv(step: str, folder: Path) -> list[str]:
    kind, _, arg = step.partition(":")
    if kind == "render":
        return ["render", str(folder), "-o", str(folder / f"render_{arg}.png"), "--camera", arg]
    if kind == "export":
        return ["export", str(folder), "-o", str(folder / f"painting.{arg}")]
    if kind == "web":
        return ["web", str(folder), "-o", str(folder / "page.html"), *(["--camera", arg] if arg else [])]
    return ["animate", str(folder), "-o", str(folder / f"{arg}.gif"), "--motion", arg, "--seconds", "2", "--fps", "12",
            "--size", "360x240"]


def _job_argv(item: dict, staging: Path) -> list[str]:
    """The job's argv with its output in ``staging`` (a painting folder, or a file in it)."""
    job, source, rest = item["argv"][0], item["argv"][1], item["argv"][2:]
    target = {"paint": staging, "render": staging / "render.png", "export": staging / "painting.glb",
              "animate": staging / "film.gif"}[job]
    return [job, source, "-o", str(target), *rest]


def run_item(item: dict, out: str | Path) -> dict:
    """Run one item in this process (a worker): the job and its steps into a staging folder, then one
    rename to ``OUT/<name>``. Returns its manifest row; an item that fails says why and leaves nothing."""
    import contextlib

    from .run import run_command

    final = Path(out) / item["name"]
    staging = Path(out) / f"{_STAGING}{os.getpid()}-{item['name']}"
    row = {"input": item["input"], "name": item["name"], "worker": f"{socket.gethostname()}:{os.getpid()}"}
    t = time.perf_counter()
    remove_tree(staging)
    staging.mkdir(parents=True)
    try:
        for argv in [_job_argv(item, staging)] + [_step_argv(s, staging) for s in item["then"]]:
            err = io.StringIO()
            with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
                try:
                    code = run_command(argv)
                except SystemExit as exc:  # a usage error
                    code = exc.code if isinstance(exc.code, int) else 0 if exc.code is None else 1
            if code != 0:
                message = err.getvalue().strip().splitlines()
                raise ImpastoError(message[-1] if message else f"impasto {argv[0]} exited with {code}")
        (staging / _MARK).write_text(json.dumps(_made_from(item)))
        replace_folder(staging, final)  # the item's folder appears whole
        row.update(status="done", seconds=round(time.perf_counter() - t, 3))
    except Exception as exc:
        remove_tree(staging)
        row.update(status="failed", seconds=round(time.perf_counter() - t, 3), error=str(exc))
    return row


def _made_from(item: dict) -> dict:
    """What an item's folder is made from, as its ``batch.json`` records it: the job's argv and steps,
    impasto's version, and the input as it is now (each file's size and modification time: a photo
    replaced under the same name is another input)."""
    from .._version import __version__

    source = Path(item["input"])
    files = [source / n for n in (PAINTING_FILE, HEIGHT_FILE, PARAMS_FILE)] if source.is_dir() else [source]
    stats = []
    for f in files:
        try:
            st = f.stat()
            stats.append([f.name, st.st_size, st.st_mtime_ns])
        except OSError:
            stats.append([f.name, None, None])
    return {"argv": item["argv"], "then": item["then"], "impasto": __version__, "input": stats}


def _complete(item: dict, out: Path) -> bool:
    """Whether ``OUT/<name>`` was made by this item from its input as it is now, by this impasto."""
    mark = out / item["name"] / _MARK
    try:
        return json.loads(mark.read_text()) == _made_from(item)
    except (OSError, ValueError):
        return False


def run(inputs, out, *, job: str = "paint", options=(), then=(), client=None, workers: int | None = None,
        scheduler: str | None = None, retries: int = 0, progress=None) -> list[dict]:
    """Run the batch; returns the manifest rows (also written to ``OUT/manifest.jsonl``).

    ``client``: a ``dask.distributed.Client`` to use as given; else one for ``scheduler`` (an address such
    as ``tcp://host:8786``), else a local cluster of ``workers`` processes (default: the cores). Failed
    items are tried again up to ``retries`` times; a worker lost mid-item has its item run elsewhere.
    """
    distributed = _dask()
    out = Path(out)
    listed = items_from(inputs, job, options, then)
    items = [i for i in listed if i.get("status") != "ignored"]
    ignored = [i for i in listed if i.get("status") == "ignored"]
    _check_outputs(items, out)
    own = client is None
    cluster = None
    lock = _lock(out) if out.is_dir() else None  # an OUT another batch is writing into: refused before any worker starts
    try:
        if own:  # before OUT is made: a scheduler that does not answer leaves nothing behind
            if scheduler:
                try:
                    client = distributed.Client(scheduler, timeout="20s")
                except OSError as exc:
                    raise ImpastoError(f"no Dask scheduler at {scheduler}: {exc}") from None
            else:
                cluster = distributed.LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                                                   processes=True, dashboard_address=":0", silence_logs=50)
                client = distributed.Client(cluster)
    except BaseException:
        if lock is not None:
            os.close(lock)
        raise
    made = not out.exists()
    rows: dict[str, dict] = {}
    pending: dict = {}  # future: (item, tries)
    try:
        out.mkdir(parents=True, exist_ok=True)
        if lock is None:
            lock = _lock(out)
        _remove_staging(out)  # items stopped by a lost worker or Ctrl-C
        todo = [i for i in items if not _complete(i, out)]
        rows.update((i["name"], {"input": i["input"], "name": i["name"], "status": "skipped"}) for i in items if i not in todo)
        if progress:
            progress("start", {"total": len(items), "skipped": len(rows), "ignored": ignored,
                               "dashboard": getattr(client, "dashboard_link", None)})
        _run_items(distributed, client, todo, out, retries, rows, pending, progress)
        _remove_staging(out)  # a lost worker's half-made item (it was run again elsewhere)
        ordered = [rows[i["name"]] for i in items] + ignored
        _write_manifest(out, ordered)
    except BaseException as exc:
        if lock is None:  # another batch holds OUT: nothing of its is touched
            if own:
                _close(client, cluster)
            own = False
            raise
        if own:  # its workers end with it, mid-item or not
            _close(client, cluster)
        else:  # a client of the caller's: what is queued is cancelled; items already running finish, whole
            client.cancel(list(pending), force=True)
        own = False
        _remove_staging(out)
        for i in items:  # finished on a worker while the batch stopped, or not run
            if i["name"] not in rows:
                rows[i["name"]] = {"input": i["input"], "name": i["name"], "status": "done" if _complete(i, out) else "not run"}
        kept = [r for r in rows.values() if r["status"] in ("done", "skipped")]
        if made and not kept:
            remove_tree(out)  # OUT is as it was: not there
            exc.add_note("nothing was written")
        else:  # resumable: the finished items stay, and the manifest says what was not run
            _write_manifest(out, [rows[i["name"]] for i in items] + ignored)
            exc.add_note(f"{len(kept)} finished item(s) kept in {out} ({MANIFEST})"
                         + ("; the same command again does the rest" if len(kept) < len(rows) else ""))
        raise
    finally:
        if own:
            _close(client, cluster)
        if lock is not None:
            os.close(lock)
    return ordered


def _run_items(distributed, client, todo, out: Path, retries: int, rows: dict, pending: dict, progress) -> None:
    """Submit ``todo`` and fill ``rows`` (by name) as items finish; failed items are tried ``retries`` more
    times. ``pending`` holds the futures not yet done, for the caller to cancel if the batch is stopped."""
    pending.update((client.submit(run_item, i, str(out), key=f"impasto-{i['name']}-{time.time_ns()}", pure=False), (i, 0))
                   for i in todo)
    queue = distributed.as_completed(list(pending))
    for future in queue:
        item, tries = pending.pop(future)
        try:
            row = future.result()
        except Exception as exc:  # the task itself was lost (a worker died too often)
            row = {"input": item["input"], "name": item["name"], "status": "failed", "error": f"{type(exc).__name__}: {exc}"}
        if row["status"] == "failed" and tries < retries:
            again = client.submit(run_item, item, str(out), key=f"impasto-{item['name']}-{time.time_ns()}", pure=False)
            pending[again] = (item, tries + 1)
            queue.add(again)
            continue
        row["tries"] = tries + 1
        rows[item["name"]] = row
        if progress:
            progress("item", row)


def _close(client, cluster) -> None:
    client.close()
    if cluster is not None:
        cluster.close()


def _lock(out: Path) -> int:
    """Lock the folder ``OUT`` itself for this batch: an open descriptor, the lock released when it is closed
    or the process ends, with nothing left behind. A second batch into the same OUT is refused instead of
    removing this one's staging folders."""
    import fcntl

    fd = os.open(out, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        raise InputError(f"another impasto batch is writing into {str(out)!r}; wait for it to finish, or choose another -o") from None
    return fd


def _remove_staging(out: Path) -> None:
    """Items' staging folders (this batch holds OUT's lock: any there are its own or a stopped batch's), and
    the staging files of the workers' commands that are gone. Only folders of that name: a photo called
    ``.impasto-batch-x.png`` stays."""
    for leftover in out.glob(f"{_STAGING}*"):
        if leftover.is_dir() and not leftover.is_symlink():
            remove_tree(leftover)
    clean_leftovers(out)


def _write_manifest(out: Path, rows: list[dict]) -> None:
    write_file(out / MANIFEST, "".join(json.dumps(r) + "\n" for r in rows))


def _main_progress():
    """A progress line over items on stderr: done / failed / skipped, items per minute, time left."""
    state = {"t0": time.perf_counter(), "done": 0, "failed": 0}

    def report(event, info):
        if event == "start":
            state.update(total=info["total"], skipped=info["skipped"])
            for row in info.get("ignored", ()):
                _say(f"impasto batch: ignoring {row['input']}: {row['note']}")
            if info.get("dashboard"):
                _say(f"impasto batch: Dask dashboard at {info['dashboard']}")
            return
        state["done" if info["status"] == "done" else "failed"] += 1
        finished = state["done"] + state["failed"]
        left = state["total"] - state["skipped"] - finished
        minutes = (time.perf_counter() - state["t0"]) / 60
        rate = finished / minutes if minutes > 0 else 0.0
        eta = left / rate * 60 if rate > 0 else 0.0
        line = (f"{finished + state['skipped']}/{state['total']}: {state['done']} done, {state['failed']} failed, "
                f"{state['skipped']} skipped, {rate:.1f} items/min, {eta:.0f} s left")
        if info["status"] == "failed":
            line += f"  [{info['name']}: {info.get('error', '')}]"
        _say(line)

    return report


def cmd_batch(args) -> int:
    t = time.perf_counter()
    rows = run(args.inputs, args.output, job=args.job, options=args.job_options, then=args.then, workers=args.workers,
               scheduler=args.scheduler, retries=args.retries, progress=_main_progress())
    counts = {s: sum(r["status"] == s for r in rows) for s in ("done", "failed", "skipped", "ignored")}
    ignored = f", {counts['ignored']} ignored (not inputs of {args.job})" if counts["ignored"] else ""
    _say(f"impasto batch: {counts['done']} done, {counts['failed']} failed, {counts['skipped']} skipped{ignored} in "
         f"{time.perf_counter() - t:.1f} s; see {Path(args.output) / MANIFEST}")
    return 1 if counts["failed"] else 0
