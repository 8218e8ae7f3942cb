"""Writing a command's outputs so that no failure loses or half-writes anything.

:class:`Outputs` is the one way impasto writes files. A command registers every output first
(:meth:`Outputs.file`, :meth:`Outputs.folder`), which checks it *before any work*: the suffix, the name's
length, that it is not one of the command's inputs, that its folder exists (missing folders are made, and
removed again on failure) and can be written, by creating the output's hidden staging file or folder
beside it. The work then writes into the staging copies (:meth:`Outputs.write`), and only when all of
it has succeeded are they renamed into place:

- a file is replaced by one ``rename``: a reader sees the old file or the new one, never a mix;
- a folder switches as a whole: the new folder takes over the files of the old one that the command
  does not own (hard links, so nothing is copied), and the two are exchanged in one step
  (``renameat2(RENAME_EXCHANGE)`` on Linux; elsewhere two renames in a row), then the old one is removed;
- a folder that is a mount point (a container's ``/out``, a USB stick's root) or holds one anywhere
  inside it (another file system mounted in it) cannot move as a whole without moving or emptying that
  file system: it is written *in place* instead, its staging folder inside it, and each file the command
  owns is replaced by one ``rename``; what is mounted in it is never moved, copied or removed.

Removing a folder (an old one, a staging one) never descends into another file system.

On any failure (an error, Ctrl-C, SIGTERM, SIGHUP) the staging copies are removed and every earlier
output is as it was. A process killed outright (SIGKILL, power loss) leaves its staging copies as hidden
``.impasto-<pid>-*`` entries; the next command that writes into the same folder removes those whose
process is gone. Every failure is an :class:`~impasto.errors.OutputError` that names the output:
``cannot write 'PATH': <reason>``.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import os
import re
import shutil
import tempfile
from pathlib import Path
from typing import Iterable

from .errors import InputError, OutputError

__all__ = ["Outputs", "write_file", "clean_leftovers", "replace_folder", "names_folder", "remove_tree", "is_mount_point",
           "other_filesystems", "STAGING_PREFIX"]

#: Hidden staging files and folders are named ``.impasto-<pid>-<random>[suffix]``.
STAGING_PREFIX = ".impasto-"
#: Suffixes of files, never of a folder: an output folder so named is a mistake (``maps -o maps.zip``).
FILE_SUFFIXES = (".zip", ".tar", ".gz", ".tgz", ".7z", ".json", ".toml", ".glb", ".gltf", ".bin", ".mp4", ".webm",
                 ".gif", ".npy", ".obj", ".ply", ".lp", ".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp", ".exr", ".html")
_STAGING = re.compile(r"^\.impasto-(\d+)-")
_RENAME_EXCHANGE = 2


def _reason(exc: OSError) -> str:
    return exc.strerror or str(exc) or type(exc).__name__


def cannot_write(path, exc: OSError) -> OutputError:
    return OutputError(f"cannot write {str(path)!r}: {_reason(exc)}")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, OSError):
        return True
    return True


def clean_leftovers(folder) -> list[Path]:
    """Remove the staging files and folders in ``folder`` left by impasto processes that are gone."""
    removed: list[Path] = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for entry in entries:
        m = _STAGING.match(entry.name)
        if m is None or _alive(int(m.group(1))):
            continue
        path = Path(entry.path)
        with contextlib.suppress(OSError):
            if entry.is_dir(follow_symlinks=False):
                remove_tree(path)
            else:
                path.unlink()
            removed.append(path)
    return removed


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths in one step (Linux ``renameat2``); False where the system cannot."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd = -100
    rc = renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), _RENAME_EXCHANGE)
    if rc == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP, errno.EOPNOTSUPP):
        return False
    raise OSError(err, os.strerror(err), str(b))


def _device(path) -> int | None:
    try:
        return os.lstat(path).st_dev
    except OSError:
        return None


def _mount_table() -> set[str]:
    """The mount points this process sees (Linux's ``/proc/self/mountinfo``; empty elsewhere): bind mounts
    of the same file system too, which share its device number."""
    try:
        with open("/proc/self/mountinfo", encoding="utf-8", errors="surrogateescape") as f:
            lines = f.read().splitlines()
    except OSError:
        return set()
    unescape = re.compile(r"\\([0-7]{3})")
    return {unescape.sub(lambda m: chr(int(m.group(1), 8)), line.split(" ")[4]) for line in lines if line.count(" ") >= 4}


def is_mount_point(path: Path) -> bool:
    """Whether the folder ``path`` is where a file system is mounted."""
    real = os.path.realpath(path)
    here, above = _device(real), _device(os.path.dirname(real))
    if here is not None and above is not None and here != above:
        return True
    return real in _mount_table() and real != os.path.dirname(real)


def other_filesystems(folder: Path, skip: Iterable[str] = ()) -> list[Path]:
    """The mount points inside ``folder`` (another file system, or a bind mount: not following links, not
    looking past the first of each). ``skip``: top-level names not looked into."""
    top = _device(folder)
    if top is None:
        return []
    table = _mount_table()
    real = os.path.realpath(folder)
    inside = sorted(m for m in table if m.startswith(real.rstrip(os.sep) + os.sep))
    skip = set(skip)
    found = [Path(folder) / os.path.relpath(m, real) for m in inside if os.path.relpath(m, real).split(os.sep)[0] not in skip]
    if table:
        return found
    for root, dirs, _ in os.walk(folder, onerror=lambda exc: None):  # where no mount table is to be had: by device
        keep = []
        for d in dirs:
            if root == str(folder) and d in skip:
                continue
            if _device(os.path.join(root, d)) != top:
                found.append(Path(root) / d)
            else:
                keep.append(d)
        dirs[:] = keep
    return found


def remove_tree(path: Path) -> None:
    """Remove the folder ``path`` and what it holds, as far as it can, without ever descending into another
    file system: a mount point inside it is left as it is, with everything on it (and so are the folders
    that lead to it)."""
    top = _device(path)
    if top is None:
        return
    table = _mount_table()
    if table and not other_filesystems(path):  # nothing mounted inside (the mount table says): the plain way
        shutil.rmtree(path, ignore_errors=True)
        return
    visited = []
    for root, dirs, files in os.walk(path, onerror=lambda exc: None):  # top down: mount points are not entered
        links = [d for d in dirs if os.path.islink(os.path.join(root, d))]
        dirs[:] = [d for d in dirs if d not in links and _device(os.path.join(root, d)) == top
                   and os.path.realpath(os.path.join(root, d)) not in table]
        visited.append((root, files + links))
    for root, names in reversed(visited):  # the deepest first
        for name in names:
            with contextlib.suppress(OSError):
                os.unlink(os.path.join(root, name))
        with contextlib.suppress(OSError):
            os.rmdir(root)


def _link_tree(src: Path, dst: Path) -> None:
    """Give ``dst`` the entry ``src`` (file, link or folder) as hard links, copying where links fail."""
    if src.is_symlink():
        os.symlink(os.readlink(src), dst)
    elif src.is_dir():
        shutil.copytree(src, dst, symlinks=True, copy_function=_link_or_copy)
    else:
        _link_or_copy(src, dst)


def _link_or_copy(src, dst) -> None:
    try:
        os.link(src, dst, follow_symlinks=False)
    except OSError:
        shutil.copy2(src, dst, follow_symlinks=False)


def _name_max(folder: Path) -> int:
    try:
        return os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError, AttributeError):
        return 255


def _through_links(path: Path) -> Path:
    """The file or folder a symbolic link names (an output written through a link replaces what it points
    to, and the link stays), or ``path`` itself."""
    try:
        return Path(os.path.realpath(path)) if path.is_symlink() else path
    except OSError:  # a name too long to look at: the checks after this say so
        return path


def _same(a: Path, b: Path) -> bool:
    try:
        if os.path.realpath(a) == os.path.realpath(b):
            return True
        return a.exists() and b.exists() and os.path.samefile(a, b)
    except OSError:
        return False


class Outputs:
    """The outputs of one command, checked before any work and written all together or not at all.

    Use as a context manager: leaving the block normally commits every output, an exception (or
    Ctrl-C) removes every staging copy and leaves the earlier outputs untouched::

        with Outputs(inputs={"painting": "in.png"}) as out:
            target = out.file("render.png", kinds=(".png",))   # checked now
            ...                                                # the work
            out.write(target, png_bytes)                       # into the staging copy
        # renamed into place here

    ``inputs`` maps a role ("painting", "heightfield", ...) to a path, or to several: an output that is
    one of them is refused.
    """

    def __init__(self, inputs: dict | None = None):
        self._inputs: list[tuple[str, Path]] = []
        for role, paths in (inputs or {}).items():
            for p in [paths] if isinstance(paths, (str, os.PathLike)) else (paths or ()):
                if isinstance(p, (str, os.PathLike)):
                    self._inputs.append((role, Path(p)))
        self._files: dict[Path, Path] = {}  # final -> staging file
        self._folders: dict[Path, tuple[Path, frozenset]] = {}  # final -> (staging folder, owned names)
        self._made: list[Path] = []  # folders made for outputs, removed again on failure
        self._written: list[Path] = []

    # ------------------------------------------------------------------ registering
    def _check_name(self, path: Path, what: str) -> Path:
        """Checks of the name alone, before anything looks at the file system under it."""
        if str(path) in ("", "."):
            raise InputError(f"{what} must name a file or folder; got {str(path)!r}")
        if path in self._files or path in self._folders:
            raise InputError(f"{what} {str(path)!r} is given twice")
        for part in path.parts:
            if len(os.fsencode(part)) > 255:
                raise OutputError(f"cannot write {str(path)!r}: the name {part[:24]!r}... is longer than the 255 bytes "
                                  "file systems allow")
        return path.parent

    def _prepare_parent(self, path: Path) -> Path:
        parent = path.parent
        self._make_parent(parent, path)
        limit = _name_max(parent)
        if len(os.fsencode(path.name)) > limit:
            raise OutputError(f"cannot write {str(path)!r}: its name is longer than the {limit} bytes this file system allows")
        clean_leftovers(parent)
        return parent

    def _make_parent(self, parent: Path, path: Path) -> None:
        if parent.is_dir():
            return
        if parent.exists():
            raise InputError(f"output {str(path)!r}: {str(parent)!r} is not a folder")
        missing = []
        p = parent
        while not p.exists() and p != p.parent:
            missing.append(p)
            p = p.parent
        try:
            parent.mkdir(parents=True)
        except OSError as exc:
            raise cannot_write(path, exc) from None
        self._made.extend(reversed(missing))

    def _refuse_input(self, path: Path, what: str, owned: Iterable[str] | None = None) -> None:
        for role, inp in self._inputs:
            if owned is None:
                hit = _same(path, inp)
            else:  # a folder: refuse it if it would replace an input inside it
                hit = any(_same(path / name, inp) for name in owned)
            if hit:
                raise InputError(f"{what} {str(path)!r} would overwrite the {role} {str(inp)!r}, an input of this "
                                 "command; choose another name")

    def file(self, path, *, kinds: Iterable[str] | None = None, what: str = "output") -> Path:
        """Register the file ``path`` (its suffix one of ``kinds``, if given); returns it as a Path.

        A refusal (here or in :meth:`folder`) abandons the outputs registered before it too."""
        try:
            return self._file(_through_links(Path(path)), kinds, what)
        except BaseException:
            self.abort()
            raise

    def _file(self, path: Path, kinds, what: str) -> Path:
        self._check_name(path, what)
        if kinds is not None:
            kinds = tuple(kinds)
            if path.suffix.lower() not in kinds:
                raise InputError(f"{what} {str(path)!r} must end in one of {', '.join(kinds)}; got {path.suffix or 'no suffix'!r}")
        self._refuse_input(path, what)
        if path.is_dir():
            raise InputError(f"{what} {str(path)!r} is a folder; expected a file name")
        if path.exists() and not path.is_file():
            raise InputError(f"{what} {str(path)!r} exists and is not a regular file (a device, pipe or socket); "
                             "impasto replaces only files")
        parent = self._prepare_parent(path)
        try:
            fd, tmp = tempfile.mkstemp(prefix=f"{STAGING_PREFIX}{os.getpid()}-", suffix=path.suffix[:16], dir=parent)
            os.close(fd)
        except OSError as exc:
            raise cannot_write(path, exc) from None
        self._files[path] = Path(tmp)
        return path

    def folder(self, path, *, owned: Iterable[str] = (), what: str = "output folder") -> Path:
        """Register the folder ``path``; the command writes the files ``owned`` (others in it are kept).

        The folder is made anew: a file of an owned name that the command does not write this time
        (``preview.png`` after ``--no-preview``) is gone from it afterwards.
        """
        try:
            return self._folder(_through_links(Path(path)), frozenset(owned), what)
        except BaseException:
            self.abort()
            raise

    def _folder(self, path: Path, owned: frozenset, what: str) -> Path:
        self._check_name(path, what)
        if path.exists() and not path.is_dir():
            raise InputError(f"{what} {str(path)!r} exists and is not a folder")
        if not path.exists() and path.suffix.lower() in FILE_SUFFIXES:
            raise InputError(f"{what} {str(path)!r} names a {path.suffix} file, but a folder is written here (its files "
                             f"inside it): give a folder's name, such as {str(path.with_suffix(''))!r}")
        self._refuse_input(path, what, owned)
        parent = self._prepare_parent(path)
        in_place = False
        if path.is_dir():
            clean_leftovers(path)
            self._refuse_owned_mounts(path, owned, what)
            in_place = is_mount_point(path) or bool(other_filesystems(path))
        try:
            # in place: the staging folder lies inside the output, on its file system (its files are renamed
            # out of it one by one); else beside it, to be exchanged with it
            tmp = Path(tempfile.mkdtemp(prefix=f"{STAGING_PREFIX}{os.getpid()}-", dir=path if in_place else parent))
            os.chmod(tmp, 0o777 & ~_umask())  # mkdtemp makes it private; the result is an ordinary folder
        except OSError as exc:
            raise cannot_write(path, exc) from None
        self._folders[path] = (tmp, owned)
        return path

    @staticmethod
    def _refuse_owned_mounts(path: Path, owned: frozenset, what: str) -> None:
        """A name the command owns (replaces or removes) must not be, or hold, another file system."""
        for name in sorted(owned):
            inner = path / name
            if inner.is_dir() and not inner.is_symlink() and (is_mount_point(inner) or other_filesystems(inner)):
                raise InputError(f"{what} {str(path)!r}: {str(inner)!r} is or holds another file system (a mount point), "
                                 "and this command would replace it; unmount it or choose another output folder")

    # ------------------------------------------------------------------ writing
    def staging(self, path) -> Path:
        """The staging path of a registered output (a file, or a file inside a registered folder)."""
        path = Path(path)
        if path in self._files:
            return self._files[path]
        for folder, (tmp, _) in self._folders.items():
            with contextlib.suppress(ValueError):
                return tmp / path.relative_to(folder)
        raise InputError(f"{str(path)!r} was not registered as an output")  # a programming error, named

    def write(self, path, data: bytes | str) -> Path:
        """Write ``data`` (bytes, or text as UTF-8) as the output ``path``; returns ``path``."""
        path = Path(path)
        target = self.staging(path)
        try:
            target.parent.mkdir(parents=True, exist_ok=True)
            with open(target, "wb") as f:
                f.write(data.encode("utf-8") if isinstance(data, str) else data)
        except OSError as exc:
            raise cannot_write(path, exc) from None
        self._written.append(path)
        return path

    def written(self, path) -> Path:
        """Record that the output ``path`` was written at its :meth:`staging` path by other means (a
        program writing the file itself, such as ffmpeg); returns ``path``."""
        path = Path(path)
        self.staging(path)  # registered, or a named error
        self._written.append(path)
        return path

    # ------------------------------------------------------------------ finishing
    def commit(self) -> list[Path]:
        """Rename every staging copy into place; returns the files written, in the order written."""
        mode = 0o666 & ~_umask()
        try:
            for final, tmp in list(self._files.items()):
                try:
                    os.chmod(tmp, mode)  # mkstemp makes the file private; the output is an ordinary file
                    os.replace(tmp, final)
                except OSError as exc:
                    raise cannot_write(final, exc) from None
                del self._files[final]
            for final, (tmp, owned) in list(self._folders.items()):
                try:
                    self._switch(final, tmp, owned)
                except OSError as exc:
                    raise cannot_write(final, exc) from None
                del self._folders[final]
        except BaseException:
            self.abort()
            raise
        self._made.clear()
        return list(self._written)

    @staticmethod
    def _switch(final: Path, tmp: Path, owned: frozenset) -> None:
        if tmp.parent == final or (final.is_dir() and (is_mount_point(final) or other_filesystems(final, skip=owned))):
            Outputs._switch_in_place(final, tmp, owned)
            return
        if not final.exists():
            try:
                os.rename(tmp, final)
                return
            except OSError as exc:  # another process made it meanwhile: replace it as any earlier folder
                if exc.errno not in (errno.ENOTEMPTY, errno.EEXIST):
                    raise
        written = set(os.listdir(tmp))
        for entry in os.scandir(final):  # keep what the command does not own
            if entry.name in written or entry.name in owned or _STAGING.match(entry.name):
                continue
            _link_tree(Path(entry.path), tmp / entry.name)
        replace_folder(tmp, final)

    @staticmethod
    def _switch_in_place(final: Path, tmp: Path, owned: frozenset) -> None:
        """Move the staging folder's entries into ``final`` one by one (each a ``rename``), and remove the
        owned entries not written this time: for a folder that is or holds a mount point."""
        written = set(os.listdir(tmp))
        for name in sorted(written):
            src, dst = tmp / name, final / name
            if dst.is_dir() and not dst.is_symlink():
                old = src  # a folder replaces a folder: swapped, then the old one (now in staging) removed
                if not _exchange(src, dst):
                    old = Path(tempfile.mkdtemp(prefix=f"{STAGING_PREFIX}{os.getpid()}-", dir=final))
                    os.rename(dst, old / name)
                    os.rename(src, dst)
                remove_tree(old)
            else:
                os.replace(src, dst)
        for name in sorted(owned - written):
            gone = final / name
            if gone.is_dir() and not gone.is_symlink():
                remove_tree(gone)
            elif gone.exists() or gone.is_symlink():
                gone.unlink()
        os.rmdir(tmp)  # empty now

    def abort(self) -> None:
        """Remove every staging copy and the folders made for the outputs; earlier outputs stay."""
        for tmp in self._files.values():
            with contextlib.suppress(OSError):
                tmp.unlink()
        for tmp, _ in self._folders.values():
            remove_tree(tmp)
        for folder in reversed(self._made):
            with contextlib.suppress(OSError):
                folder.rmdir()
        self._files.clear()
        self._folders.clear()
        self._made.clear()

    def __enter__(self) -> "Outputs":
        return self

    def __exit__(self, kind, exc, tb) -> None:
        if kind is None:
            self.commit()
        else:
            self.abort()


def replace_folder(new: Path, final: Path) -> None:
    """Put the folder ``new`` at ``final`` in one step (exchanged with the folder there, which is then removed
    without descending into another file system; a plain rename where there was none)."""
    if not final.exists() and not final.is_symlink():
        try:
            os.rename(new, final)
            return
        except OSError as exc:  # another process made it meanwhile: replaced as any earlier folder
            if exc.errno not in (errno.ENOTEMPTY, errno.EEXIST):
                raise
    if not _exchange(new, final):  # elsewhere: two renames in a row
        old = Path(tempfile.mkdtemp(prefix=f"{STAGING_PREFIX}{os.getpid()}-", dir=final.parent))
        os.rmdir(old)
        os.rename(final, old)
        os.rename(new, final)
        new = old
    remove_tree(new)  # the old folder, now under the staging name


def names_folder(out) -> bool:
    """Whether the output ``out`` the user named is a folder rather than a file: a name ending in ``/``, an
    existing folder, or a name without a suffix (``site.v2/`` and ``www.example.org/`` are folders, dots
    and all)."""
    text = os.fspath(out)
    return text.endswith(("/", os.sep)) or Path(text).is_dir() or not Path(text).suffix


def write_file(path, data: bytes | str, *, kinds: Iterable[str] | None = None, inputs: dict | None = None) -> Path:
    """Write one file atomically (an :class:`Outputs` of one file); returns its path."""
    with Outputs(inputs) as out:
        out.write(out.file(path, kinds=kinds), data)
    return Path(path)
