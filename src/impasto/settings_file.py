"""Render settings as files: JSON or TOML (by suffix), read back into the same :class:`RenderSettings`.

What the viewer saves with ``--save-settings`` is what ``impasto render --settings FILE`` reads, so a
render reproduces what the user saw. The layout mirrors the dataclasses::

    mode = "both"            # every RenderSettings field; absent ones keep their defaults
    height_scale = 0.05
    size = [1280, 720]       # omitted when None (TOML has no null)
    [material]  ambient, diffuse, specular, shininess, blend
    [light]     kind (directional or point), then direction or position
    [camera]    preset, azimuth, elevation, distance, fov, pan, zoom

Colours: ``background`` is sRGB in [0, 1]; material colours are linear (as in :mod:`impasto.scene`).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

from .errors import InputError
from .outputs import write_file
from .scene import LIGHTS, Camera, Material, RenderSettings

__all__ = ["settings_to_dict", "settings_from_dict", "save_settings", "load_settings", "check_settings_path", "settings_text",
           "SETTINGS_SUFFIXES"]

SETTINGS_SUFFIXES = (".json", ".toml")
_PARTS = {"material": Material, "light": None, "camera": Camera}  # the light: the class its kind names


def _plain(value):
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    return value


def settings_to_dict(settings: RenderSettings) -> dict:
    """A JSON/TOML-ready dict of ``settings``; fields that are None are left out."""
    out = {}
    for f in dataclasses.fields(settings):
        value = getattr(settings, f.name)
        if f.name in _PARTS:
            part = {g.name: _plain(getattr(value, g.name)) for g in dataclasses.fields(value)}
            if f.name == "light":
                part = {"kind": value.kind, **part}
            out[f.name] = {k: v for k, v in part.items() if v is not None}
        elif value is not None:
            out[f.name] = _plain(value)
    return out


def _build(kind, data, where: str):
    if not isinstance(data, dict):
        raise InputError(f"{where} must be a table of settings; got {type(data).__name__}")
    names = [f.name for f in dataclasses.fields(kind)]
    unknown = sorted(set(data) - set(names))
    if unknown:
        raise InputError(f"{where} has unknown setting(s) {', '.join(unknown)}; known: {', '.join(names)}")
    values = {k: tuple(v) if isinstance(v, list) else v for k, v in data.items()}
    return kind, values


def _light_kind(table, where: str):
    """The light class a ``[light]`` table's ``kind`` names (default directional), and the rest of the table."""
    if not isinstance(table, dict):
        raise InputError(f"{where} must be a table of settings; got {type(table).__name__}")
    rest = dict(table)
    kind = rest.pop("kind", "directional")
    if kind not in LIGHTS:
        raise InputError(f"{where} kind must be one of {', '.join(LIGHTS)}; got {kind!r}")
    return LIGHTS[kind], rest


def settings_from_dict(data: dict, where: str = "settings") -> RenderSettings:
    """The :class:`RenderSettings` a dict describes (from :func:`settings_to_dict` or a file)."""
    kind, values = _build(RenderSettings, data, where)
    try:
        for name, part in _PARTS.items():
            if name in values:
                table = data[name]
                if name == "light":
                    part, table = _light_kind(table, f"{where} [light]")
                sub, sub_values = _build(part, table, f"{where} [{name}]")
                values[name] = sub(**sub_values)
        return kind(**values)
    except InputError as exc:
        raise InputError(exc.args[0] if str(exc).startswith(where) else f"{where}: {exc}") from None
    except TypeError as exc:
        raise InputError(f"{where}: {exc}") from None


def check_settings_path(path) -> str:
    """The suffix of a settings file name (.json or .toml), or an error naming the file."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in SETTINGS_SUFFIXES:
        raise InputError(f"settings file {str(path)!r} must end in .json or .toml; got {path.suffix or 'no suffix'!r}")
    return suffix


def settings_text(path, settings: RenderSettings) -> str:
    """``settings`` as the text of the file ``path`` (JSON or TOML, by its suffix)."""
    data = settings_to_dict(settings)
    if check_settings_path(path) == ".json":
        return json.dumps(data, indent=2) + "\n"
    import tomli_w

    return tomli_w.dumps(data)


def save_settings(path, settings: RenderSettings) -> Path:
    """Write ``settings`` to ``path`` (.json or .toml), atomically."""
    return write_file(path, settings_text(path, settings), kinds=SETTINGS_SUFFIXES)


def load_settings(path, height_scale: float | None = None) -> RenderSettings:
    """Read settings written by :func:`save_settings` (or by hand) from a .json or .toml file.

    ``height_scale``: the scale to use where the file gives none (a painting folder's recorded relief:
    a settings file of the light and camera alone does not turn the relief to the default)."""
    from .io import read_data_file

    path = Path(path)
    check_settings_path(path)
    data = read_data_file(path, "settings file")
    if height_scale is not None and "height_scale" not in data:
        data = {**data, "height_scale": height_scale}
    return settings_from_dict(data, where=f"settings file {str(path)!r}")
