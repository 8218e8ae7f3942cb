"""Files the tests make or read back by hand, without impasto's own code: a .glb's JSON and float
accessors, a UV-mapped square as an OBJ."""

import json
from pathlib import Path

import numpy as np


def glb_json(path):
    """The JSON chunk of a .glb file."""
    data = Path(path).read_bytes()
    length = int.from_bytes(data[12:16], "little")
    return json.loads(data[20:20 + length])


def glb_accessor(path, doc, index):
    """Accessor ``index`` of the .glb at ``path`` (its JSON ``doc``), float32 (count, components)."""
    data = Path(path).read_bytes()
    jlen = int.from_bytes(data[12:16], "little")
    blob = data[20 + jlen + 8:]
    acc = doc["accessors"][index]
    view = doc["bufferViews"][acc["bufferView"]]
    n = {"VEC4": 4, "VEC3": 3, "VEC2": 2, "SCALAR": 1}[acc["type"]]
    arr = np.frombuffer(blob, np.float32, count=acc["count"] * n, offset=view["byteOffset"])
    return arr.reshape(acc["count"], n)


def square_obj(path, mirror: bool):
    """A unit square (two triangles) in the x-y plane, facing +z, with u along +x or, mirrored, along -x."""
    u = (lambda x: 1 - x) if mirror else (lambda x: x)
    corners = [(0, 0), (1, 0), (1, 1), (0, 1)]
    lines = [f"v {x - 0.5} {y - 0.5} 0" for x, y in corners] + [f"vt {u(x)} {y}" for x, y in corners]
    faces = ["f 1/1 2/2 3/3", "f 1/1 3/3 4/4"]
    path.write_text("\n".join(lines + faces) + "\n")
    return path
