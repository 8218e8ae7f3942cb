"""The last few GPU resources made for some keys, least recently used first (:class:`Recent`): what a
renderer keeps of meshes, render targets and heightfield passes while a viewer's sliders visit many."""

from __future__ import annotations

from collections import OrderedDict

__all__ = ["KEEP_RECENT", "Recent"]

#: Resources of one kind kept per renderer (least recently used go first).
KEEP_RECENT = 4


class Recent:
    """The last :data:`KEEP_RECENT` GPU resources made for some keys, least recently used first:
    ``get(key, make)`` makes one the first time it is asked for, and ``release(value)`` frees each one
    that falls out."""

    def __init__(self, release):
        self._items: OrderedDict = OrderedDict()
        self._release = release

    def __contains__(self, key) -> bool:
        return key in self._items

    def __len__(self) -> int:
        return len(self._items)

    def __iter__(self):
        return iter(self._items)

    def get(self, key, make):
        if key not in self._items:
            self._items[key] = make()
            while len(self._items) > KEEP_RECENT:
                self._release(self._items.popitem(last=False)[1])
        self._items.move_to_end(key)
        return self._items[key]

    def put(self, key, value) -> None:
        """Keep ``value`` (made elsewhere, e.g. on another thread) for ``key``, unless one is kept already."""
        self.get(key, lambda: value)

    def clear(self) -> None:
        for value in self._items.values():
            self._release(value)
        self._items.clear()
