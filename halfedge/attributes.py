"""Per-element attributes: dict-like stores of numpy arrays with a checked length.

They play the role of OpenMesh's properties::

    mesh.vertex_data["temperature"] = np.zeros(mesh.n_vertices)
    mesh.face_data["normal"] = normals            # (F, 3)

Each stored value is a copy of what was given (so later edits of the caller's
array do not silently change the mesh's data, and the reverse), and its first
axis must have one entry per element.

The stores follow topology editing (see :mod:`halfedge.editing`): rows are
added for new elements, and garbage collection drops the rows of deleted
elements. ``store[name]`` is a (writable) view of the current rows; after an
edit take it again, since the rows may have moved to a larger buffer.
"""

from __future__ import annotations

from collections.abc import MutableMapping
from typing import Callable, Iterator

import numpy as np

from .errors import MeshError

__all__ = ["AttributeStore"]


class AttributeStore(MutableMapping):
    """A dict of numpy arrays, each with one row per element of one kind.

    Parameters
    ----------
    element : str
        Name of the element kind ("vertex", "face", "edge", "halfedge"),
        used in error messages.
    count : callable () -> int or None
        Returns the current number of elements; it is read at every access,
        so the store follows a mesh whose size changes. ``None`` means the
        mesh is gone (the mesh holds its stores, not the reverse): the store
        then keeps the last size it knew, which editing keeps up to date.
    """

    def __init__(self, element: str, count: Callable[[], int | None]):
        self._element = element
        self._count = count
        self._size = count() or 0
        self._arrays: dict[str, np.ndarray] = {}

    def _current_size(self) -> int:
        """The element count: the mesh's while it lives, else the last one known."""
        n = self._count()
        if n is not None:
            self._size = n
        return self._size

    def __getitem__(self, name: str) -> np.ndarray:
        return self._arrays[name][: self._current_size()]

    def __setitem__(self, name: str, value) -> None:
        array = np.array(value, copy=True)
        expected = self._current_size()
        if array.ndim == 0 or array.shape[0] != expected:
            got = "a scalar" if array.ndim == 0 else f"{array.shape[0]} rows (shape {array.shape})"
            raise MeshError(
                f"{self._element} attribute {name!r} needs one row per {self._element} "
                f"({expected} rows), got {got}"
            )
        self._arrays[name] = array

    def __delitem__(self, name: str) -> None:
        del self._arrays[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._arrays)

    def __len__(self) -> int:
        return len(self._arrays)

    def __repr__(self) -> str:
        items = ", ".join(f"{k!r}: {self[k].dtype}{list(self[k].shape)}" for k in self._arrays)
        return f"<{self._element} data {{{items}}}>"

    def copy_to(self, other: "AttributeStore") -> None:
        """Copy every array of this store into ``other`` (same element count)."""
        for name in self._arrays:
            other[name] = self[name]

    # ------------------------------------- used by topology editing (halfedge.editing)
    def extend_rows(self, n_old: int, n_new: int, rows) -> None:
        """Add rows ``n_old:n_new`` to every array: ``rows(current_rows)`` gives them.

        Used by topology editing, for new elements. Buffers grow
        geometrically, so adding one element is amortized O(1). The store's
        size becomes ``n_new``.
        """
        for name, buffer in self._arrays.items():
            if buffer.shape[0] < n_new:
                grown = np.empty((n_new + n_new // 2 + 8,) + buffer.shape[1:], dtype=buffer.dtype)
                grown[:n_old] = buffer[:n_old]
                self._arrays[name] = buffer = grown
            buffer[n_old:n_new] = rows(buffer[:n_old])
        self._size = n_new

    def assign_row(self, index: int, n: int, value) -> None:
        """Set row ``index`` of every array to ``value(current_rows)`` (``n`` current rows).

        Used by topology editing (a collapse rewrites the surviving vertex's row).
        """
        for buffer in self._arrays.values():
            buffer[index] = value(buffer[:n])

    def compact_rows(self, keep: np.ndarray) -> None:
        """Keep the rows where ``keep`` (a bool array over the current rows) is True.

        Used by topology editing (garbage collection). The store's size becomes
        the number of kept rows.
        """
        for name, buffer in self._arrays.items():
            self._arrays[name] = buffer[: keep.size][keep]
        self._size = int(np.count_nonzero(keep))
