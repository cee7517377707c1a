"""A small cache of values computed from a mesh's connectivity alone (eigenbases, layouts, structure)."""
from __future__ import annotations

import hashlib
from collections import OrderedDict
from typing import Any, Callable, Hashable

import numpy as np

__all__ = ["ConnectivityCache"]


class ConnectivityCache:
    """The last ``size`` values computed from a connectivity alone (eigenbases, partitions): every read
    of a mesh whose faces and vertex count are unchanged (another key, noise, quantisation, a rotation)
    reuses them instead of solving again."""

    _every: list["ConnectivityCache"] = []  # each cache made (module-level ones: :meth:`clear_all`)

    def __init__(self, size: int):
        self.size = int(size)
        self._items: OrderedDict = OrderedDict()
        ConnectivityCache._every.append(self)

    def get(self, faces: np.ndarray, num_vertices: int, params: Hashable, compute: Callable[[], Any]) -> Any:
        """The value for ``(faces, num_vertices, params)``, from ``compute()`` the first time."""
        faces = np.ascontiguousarray(faces, dtype=np.int64)
        key = (hashlib.blake2b(faces.tobytes()).digest(), int(num_vertices), faces.shape, params)
        if key in self._items:
            self._items.move_to_end(key)
            return self._items[key]
        value = self._items[key] = compute()
        while len(self._items) > self.size:
            self._items.popitem(last=False)
        return value

    def clear(self) -> None:
        """Forget every value (the next read solves again, as a new process would)."""
        self._items.clear()

    @classmethod
    def clear_all(cls) -> None:
        """Forget the values of every cache (a read then costs what it would in a new process)."""
        for cache in cls._every:
            cache.clear()
