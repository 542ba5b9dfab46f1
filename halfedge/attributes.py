"""Per-element attributes: dict-like stores of numpy arrays with a checked length.

They play the role of OpenMesh's properties::

    mesh.vertex_data["temperature"] = np.zeros(mesh.n_vertices)
    mesh.face_data["normal"] = normals            # (F, 3)

Each stored value is a copy of what was given (so later edits of the caller's
array do not silently change the mesh's data, and the reverse), and its first
axis must have one entry per element.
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
    count : callable () -> int
        Returns the current number of elements; it is read at every
        assignment, so the store follows a mesh whose size changes.
    """

    def __init__(self, element: str, count: Callable[[], int]):
        self._element = element
        self._count = count
        self._arrays: dict[str, np.ndarray] = {}

    def __getitem__(self, name: str) -> np.ndarray:
        return self._arrays[name]

    def __setitem__(self, name: str, value) -> None:
        array = np.array(value, copy=True)
        expected = self._count()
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
        items = ", ".join(f"{k!r}: {v.dtype}{list(v.shape)}" for k, v in self._arrays.items())
        return f"<{self._element} data {{{items}}}>"

    def copy_to(self, other: "AttributeStore") -> None:
        """Copy every array of this store into ``other`` (same element count)."""
        for name, array in self._arrays.items():
            other[name] = array
