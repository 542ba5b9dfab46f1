"""Reading and writing meshes: Wavefront OBJ, OFF and PLY.

Two levels are offered for each format:

* ``read_obj(path)`` / ``read_off`` / ``read_ply`` / ``read_mesh`` return a
  :class:`~halfedge.SurfaceMesh`;
* ``read_obj_arrays(path)`` / ``read_off_arrays`` / ``read_ply_arrays`` /
  ``read_mesh_arrays`` return the raw ``(vertices, faces)``: a ``(V, 3)``
  float64 array and either an ``(F, k)`` int64 array (every face has ``k``
  vertices) or, for mixed polygon sizes, a list of ``F`` int64 arrays.

Vertex order and face order are those of the file; nothing is merged, split
(OBJ texture seams do not split vertices) or dropped. Indices are 0-based in
the result whatever the file format uses.

Every problem with a file raises :class:`~halfedge.MeshFileError` whose
message starts with ``file:line:`` (the line is 1-based, omitted when the
problem has no line, e.g. in binary PLY data)::

    spot.obj:17: face index 9999 out of range (file has 2930 vertices)

Errors found when building the mesh (non-manifold edges and the like) keep
their class and get the file name put in front of their message.

How the readers are fast
------------------------
Each text reader has a vectorized fast path and a line-by-line reference
parser. The fast path reads the bytes once, finds every line end with one
numpy comparison, selects the lines of one kind (``v``, ``f``, vertex rows,
face rows) by their first bytes, counts the tokens of each line with one
numpy pass, strips OBJ ``/t/n`` suffixes with one bytes regex and converts
all numbers of a kind with one C-level call (``numpy.fromstring``). It gives
up on anything unusual; the reference parser then reads the file again and
either returns the same arrays or raises the error naming the exact line.
The reference parser is the specification: the tests check that both agree.
"""

from __future__ import annotations

import os
import re
import struct
import warnings
from pathlib import Path
from typing import List, Tuple, Union

import numpy as np

from .errors import MeshError, MeshFileError

__all__ = [
    "read_mesh",
    "read_repaired",
    "write_mesh",
    "read_mesh_arrays",
    "read_obj",
    "read_obj_arrays",
    "write_obj",
    "read_off",
    "read_off_arrays",
    "write_off",
    "read_ply",
    "read_ply_arrays",
    "write_ply",
    "SUPPORTED_SUFFIXES",
]

Faces = Union[np.ndarray, List[np.ndarray]]
MeshArrays = Tuple[np.ndarray, Faces]

SUPPORTED_SUFFIXES = (".obj", ".off", ".ply")


class _Fallback(Exception):
    """Raised by a fast path that cannot vouch for its result."""


# ---------------------------------------------------------------- helpers
def _name(path) -> str:
    return os.fspath(path) if not isinstance(path, bytes) else os.fsdecode(path)


def _read_bytes(path) -> Tuple[str, bytes]:
    name = _name(path)
    try:
        with open(path, "rb") as stream:
            return name, stream.read()
    except FileNotFoundError as error:
        raise MeshFileError(f"{name}: no such file") from error
    except IsADirectoryError as error:
        raise MeshFileError(f"{name}: is a directory, not a mesh file") from error
    except OSError as error:
        raise MeshFileError(f"{name}: cannot read file ({error.strerror or error})") from error


def _line_of(data: bytes, offset: int) -> int:
    """1-based line number of byte ``offset``."""
    return data.count(b"\n", 0, offset) + 1


def _check_text(name: str, data: bytes) -> None:
    """Raise unless ``data`` is UTF-8 text without NUL bytes."""
    nul = data.find(b"\0")
    if nul >= 0:
        raise MeshFileError(
            f"{name}:{_line_of(data, nul)}: not a text file (NUL byte at offset {nul})"
        )
    if data.isascii():
        return
    try:
        data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise MeshFileError(
            f"{name}:{_line_of(data, error.start)}: not a text file "
            f"(byte 0x{data[error.start]:02x} at offset {error.start} is not UTF-8)"
        ) from None


def _normalize_newlines(data: bytes) -> bytes:
    """CRLF and lone CR become LF (line numbers are those of ``bytes.splitlines``)."""
    if b"\r" in data:
        data = data.replace(b"\r\n", b"\n").replace(b"\r", b"\n")
    return data


def _quote(line: bytes, limit: int = 80) -> str:
    text = line.decode("utf-8", "replace").strip()
    if len(text) > limit:
        text = text[: limit - 3] + "..."
    return repr(text)


def _numbers(buffer: bytes, dtype, count: int) -> np.ndarray:
    """Parse exactly ``count`` whitespace-separated numbers (one C-level call).

    Raises ``_Fallback`` if the text holds anything else.
    """
    if count == 0:
        if buffer.strip():
            raise _Fallback
        return np.empty(0, dtype=dtype)
    try:
        with warnings.catch_warnings():
            # older numpy only warns (and truncates) on text it cannot parse
            warnings.simplefilter("error", DeprecationWarning)
            values = np.fromstring(buffer, dtype=dtype, sep=" ")
    except (ValueError, DeprecationWarning) as error:
        raise _Fallback from error
    if values.size != count:
        raise _Fallback
    return values


def _split_faces(flat: np.ndarray, sizes: np.ndarray) -> Faces:
    """(F, k) array if all faces have ``k`` vertices, else a list of arrays."""
    if sizes.size and (sizes == sizes[0]).all():
        return flat.reshape(sizes.size, int(sizes[0]))
    return np.split(flat, np.cumsum(sizes)[:-1])


_INT = re.compile(rb"[+-]?[0-9]+\Z")


def _int(token: bytes) -> int:
    if not _INT.match(token):
        raise ValueError(token)
    return int(token)


def _float(token: bytes) -> float:
    if b"_" in token:
        raise ValueError(token)
    return float(token)


def _faces_from_lists(faces: List[List[int]]) -> Faces:
    sizes = np.fromiter(map(len, faces), dtype=np.int64, count=len(faces))
    flat = np.fromiter((i for face in faces for i in face), dtype=np.int64, count=int(sizes.sum()))
    return _split_faces(flat, sizes)


def _to_mesh(name: str, vertices: np.ndarray, faces: Faces):
    from .mesh import SurfaceMesh

    try:
        return SurfaceMesh(vertices, faces)
    except MeshFileError:
        raise
    except MeshError as error:
        # Keep the error class (NonManifoldEdgeError, ...) and name the file.
        try:
            renamed = type(error)(f"{name}: {error}")
        except Exception:  # pragma: no cover - exotic subclass signature
            raise error from None
        raise renamed from error


def _faces_of(mesh) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions (V, 3) float64, flat face corners (sum k,) int64 and sizes (F,)."""
    positions = np.asarray(mesh.positions, dtype=np.float64)
    fv = np.asarray(mesh.fv_indices(), dtype=np.int64)
    sizes = np.asarray(mesh.face_sizes(), dtype=np.int64)
    if fv.size and fv.shape[1] and (sizes == fv.shape[1]).all():
        flat = fv.ravel()
    else:
        flat = fv[fv >= 0]  # padding is trailing, so row-major order is kept
    return positions, flat, sizes


def _format_floats(rows: np.ndarray, prefix: str) -> str:
    """One line per row, ``prefix`` then the values in shortest round-trip form."""
    if rows.shape[0] == 0:
        return ""
    line = prefix + " ".join(["%r"] * rows.shape[1]) + "\n"
    return (line * rows.shape[0]) % tuple(rows.ravel().tolist())


def _format_rows(flat: np.ndarray, sizes: np.ndarray, prefix: str) -> str:
    """Lines ``prefix i j k ...`` holding consecutive runs of ``flat`` of lengths ``sizes``."""
    if sizes.size == 0:
        return ""
    if (sizes == sizes[0]).all():
        line = prefix + " ".join(["%d"] * int(sizes[0])) + "\n"
        return (line * sizes.size) % tuple(flat.tolist())
    last = np.zeros(flat.size, dtype=bool)
    last[np.cumsum(sizes) - 1] = True
    separators = np.where(last, "\n" + prefix, " ").tolist()
    separators[-1] = "\n"
    tokens = map(str, flat.tolist())
    return prefix + "".join([s for pair in zip(tokens, separators) for s in pair])


def _write_bytes(path, payload: bytes) -> None:
    name = _name(path)
    try:
        with open(path, "wb") as stream:
            stream.write(payload)
    except OSError as error:
        raise MeshFileError(f"{name}: cannot write file ({error.strerror or error})") from error


# -------------------------------------------------------------------- OBJ
_OBJ_SLASH = re.compile(rb"/\S*")
_COMMENT = re.compile(rb"#[^\n]*")
_LEADING_WS = re.compile(rb"^[ \t\x0b\x0c]+", re.M)
_OBJ_VERTEX_SIZES = (3, 4, 6)  # x y z, x y z w, x y z r g b
_SEPARATES_KEYWORD = np.zeros(256, dtype=bool)  # what may follow "v" or "f"
_SEPARATES_KEYWORD[[9, 10, 11, 12, 32, ord("#")]] = True


def _line_table(data: bytes):
    """A uint8 view of ``data`` and the offsets of each line's first byte and newline."""
    if not data.endswith(b"\n"):
        data += b"\n"
    buf = np.frombuffer(data, dtype=np.uint8)
    ends = np.flatnonzero(buf == 10)
    starts = np.empty_like(ends)
    starts[0] = 0
    starts[1:] = ends[:-1] + 1
    return buf, starts, ends


def _select_lines(buf: np.ndarray, starts: np.ndarray, ends: np.ndarray, which: np.ndarray):
    """Concatenate the lines ``which`` (sorted, non-empty) of ``buf``, each with its newline.

    Returns the bytes as a new writable uint8 array and the offset of each
    selected line's first byte in it.
    """
    lengths = ends[which] - starts[which] + 1
    breaks = np.flatnonzero(np.diff(which) != 1)
    if breaks.size < 64:  # a few blocks of consecutive lines: slice them
        first = np.concatenate(([0], breaks + 1))
        last = np.concatenate((breaks, [which.size - 1]))
        pieces = [buf[starts[which[a]] : ends[which[b]] + 1] for a, b in zip(first, last)]
        chunk = np.concatenate(pieces) if len(pieces) > 1 else pieces[0].copy()
    else:
        select = np.zeros(starts.size, dtype=bool)
        select[which] = True
        chunk = buf[np.repeat(select, ends - starts + 1)]
    return chunk, np.cumsum(lengths) - lengths


def _tokens_per_line(chunk: np.ndarray, line_start: np.ndarray) -> np.ndarray:
    """Number of tokens (runs of bytes > 32) on each line of ``chunk``; one numpy pass."""
    blank = chunk <= 32
    token_start = ~blank
    token_start[1:] &= blank[:-1]
    return np.add.reduceat(token_start, line_start, dtype=np.int32).astype(np.int64)


def _line_numbers(buf, starts, ends, which, dtype):
    """All numbers on the lines ``which``, flat, and how many each line holds."""
    chunk, line_start = _select_lines(buf, starts, ends, which)
    counts = _tokens_per_line(chunk, line_start)
    return _numbers(chunk.tobytes(), dtype, int(counts.sum())), counts


def _float_table(buf, starts, ends, which, min_width: int) -> np.ndarray:
    """Rows of floats, one per line ``which``, all of the same width >= ``min_width``."""
    values, counts = _line_numbers(buf, starts, ends, which, np.float64)
    width = int(counts[0])
    if width < min_width or not (counts == width).all():
        raise _Fallback
    return values.reshape(which.size, width)


def _counted_lists(values: np.ndarray, counts: np.ndarray):
    """Split rows ``k i1 ... ik [ignored extras]`` into flat indices and sizes ``k``."""
    start = np.cumsum(counts) - counts
    sizes = values[start]
    if (sizes < 0).any() or (sizes + 1 > counts).any():
        raise _Fallback
    if (sizes + 1 == counts).all():
        keep = np.ones(values.size, dtype=bool)
        keep[start] = False
        return values[keep], sizes
    if (sizes == sizes[0]).all():  # uniform faces followed by e.g. a colour
        return values[start[:, None] + 1 + np.arange(int(sizes[0]))].ravel(), sizes
    raise _Fallback


def _blank_keywords(chunk: np.ndarray, line_start: np.ndarray):
    """Blank the one-letter keyword of each line and drop ``#`` comments."""
    chunk[line_start] = 32
    if (chunk == ord("#")).any():
        chunk = np.frombuffer(_COMMENT.sub(b"", chunk.tobytes()), dtype=np.uint8)
        ends = np.flatnonzero(chunk == 10)
        line_start = np.concatenate(([0], ends[:-1] + 1))
    return chunk, line_start


def _obj_fast(data: bytes, stripped: bool = False) -> MeshArrays:
    """Vectorized OBJ parser; raises ``_Fallback`` on anything unusual."""
    buf, starts, ends = _line_table(data)
    first = buf[starts]
    if not stripped and ((first == 32) | (first == 9) | (first == 11) | (first == 12)).any():
        return _obj_fast(_LEADING_WS.sub(b"", data), stripped=True)
    after = _SEPARATES_KEYWORD[buf[np.minimum(starts + 1, buf.size - 1)]]
    is_vertex = (first == ord("v")) & after
    is_face = (first == ord("f")) & after
    n_vertices = int(np.count_nonzero(is_vertex))
    if not is_face.any():
        raise _Fallback

    # vertices: all coordinates in one numpy call
    if n_vertices:
        chunk, line_start = _select_lines(buf, starts, ends, np.flatnonzero(is_vertex))
        chunk, line_start = _blank_keywords(chunk, line_start)
        counts = _tokens_per_line(chunk, line_start)
        if (counts == counts[0]).all():
            width = int(counts[0])
            if width not in _OBJ_VERTEX_SIZES:
                raise _Fallback
            values = _numbers(chunk.tobytes(), np.float64, width * n_vertices)
            vertices = values.reshape(n_vertices, width)[:, :3]
        else:
            if not np.isin(counts, _OBJ_VERTEX_SIZES).all():
                raise _Fallback
            values = _numbers(chunk.tobytes(), np.float64, int(counts.sum()))
            offset = np.cumsum(counts) - counts
            vertices = values[offset[:, None] + np.arange(3)]
        if not np.isfinite(vertices).all():
            raise _Fallback
        vertices = np.ascontiguousarray(vertices)
        del chunk
    else:
        vertices = np.empty((0, 3))

    # faces: blank keywords, strip /t/n suffixes with one regex, one numpy call
    chunk, line_start = _select_lines(buf, starts, ends, np.flatnonzero(is_face))
    chunk, line_start = _blank_keywords(chunk, line_start)
    sizes = _tokens_per_line(chunk, line_start)
    if (sizes < 3).any():
        raise _Fallback
    text = chunk.tobytes()
    del chunk
    if b"/" in text:
        text = _OBJ_SLASH.sub(b"", text)
    flat = _numbers(text, np.int64, int(sizes.sum()))
    negative = flat < 0
    if negative.any():
        # a negative index counts back from the last vertex read before its line
        before = np.cumsum(is_vertex)[is_face]
        flat = np.where(negative, np.repeat(before, sizes) + flat, flat - 1)
    else:
        flat -= 1
    if flat.min() < 0 or flat.max() >= n_vertices:
        raise _Fallback
    return vertices, _split_faces(flat, sizes)


def _strip_comment(line: bytes) -> bytes:
    hash_at = line.find(b"#")
    return line if hash_at < 0 else line[:hash_at]


def _obj_reference(name: str, data: bytes) -> MeshArrays:
    """Line-by-line OBJ parser: the specification of what the fast path accepts."""
    vertices: List[Tuple[float, float, float]] = []
    faces: List[List[int]] = []
    face_lines: List[Tuple[int, bytes, List[int]]] = []  # for range errors
    lines = data.split(b"\n")
    i = 0
    while i < len(lines):
        number = i + 1
        line = lines[i]
        i += 1
        raw = line
        line = _strip_comment(line)
        while line.endswith(b"\\") and i < len(lines):  # continuation line
            raw += b" " + lines[i]
            line = line[:-1] + b" " + _strip_comment(lines[i])
            i += 1
        tokens = line.split()
        if not tokens:
            continue
        key = tokens[0]
        if key == b"v":
            try:
                if len(tokens) - 1 not in _OBJ_VERTEX_SIZES:
                    raise ValueError
                xyz = tuple(_float(t) for t in tokens[1:4])
            except ValueError:
                raise MeshFileError(f"{name}:{number}: malformed vertex line {_quote(raw)}") from None
            if not all(np.isfinite(xyz)):
                raise MeshFileError(f"{name}:{number}: non-finite vertex coordinate in {_quote(raw)}")
            vertices.append(xyz)
        elif key == b"f":
            if len(tokens) < 4:
                raise MeshFileError(
                    f"{name}:{number}: face with {len(tokens) - 1} vertices in {_quote(raw)} "
                    "(a face needs at least 3)"
                )
            face = []
            for token in tokens[1:]:
                try:
                    index = _int(token.split(b"/")[0])
                except ValueError:
                    raise MeshFileError(
                        f"{name}:{number}: malformed face index {token.decode('utf-8', 'replace')!r} "
                        f"in {_quote(raw)}"
                    ) from None
                if index == 0:
                    raise MeshFileError(
                        f"{name}:{number}: face index 0 is invalid (OBJ indices start at 1)"
                    )
                if index < 0:
                    if -index > len(vertices):
                        raise MeshFileError(
                            f"{name}:{number}: relative face index {index} out of range "
                            f"({len(vertices)} vertices read so far)"
                        )
                    index += len(vertices)
                else:
                    index -= 1
                face.append(index)
            faces.append(face)
            face_lines.append((number, raw, face))
    if not faces:
        raise MeshFileError(f"{name}: no faces found (not an OBJ mesh, or only points/lines)")
    n_vertices = len(vertices)
    for number, raw, face in face_lines:
        for index in face:
            if index >= n_vertices:
                raise MeshFileError(
                    f"{name}:{number}: face index {index + 1} out of range "
                    f"(file has {n_vertices} vertices)"
                )
    positions = np.array(vertices, dtype=np.float64).reshape(-1, 3)
    return positions, _faces_from_lists(faces)


def read_obj_arrays(path) -> MeshArrays:
    """Read a Wavefront OBJ file into raw arrays.

    Only ``v`` and ``f`` lines are interpreted. A ``v`` line has 3 coordinates,
    or 4 (the 4th, the homogeneous weight ``w``, is ignored: no division is
    done), or 6 (``x y z r g b``, the common vertex-colour extension; the
    colour is ignored). Face corners may be ``a``, ``a/t``, ``a//n`` or
    ``a/t/n``; only the vertex index ``a`` is used. Indices are 1-based; a
    negative index counts back from the last vertex read before its line
    (``-1`` is that vertex). Faces may have any number (>= 3) of vertices.
    Comments (``#`` to the end of a line), blank lines, CRLF line ends,
    backslash line continuations and every other statement (``vt``, ``vn``,
    ``vp``, ``o``, ``g``, ``s``, ``usemtl``, ``mtllib``, ``l``, ``p``, ...)
    are accepted and ignored. Vertices are kept in file order and are not
    split at texture or normal seams.

    Parameters
    ----------
    path : str or os.PathLike
        The file to read.

    Returns
    -------
    vertices : (V, 3) numpy.ndarray of float64
        Vertex positions in file order.
    faces : (F, k) numpy.ndarray of int64, or list of F numpy.ndarray of int64
        0-based vertex indices of each face in file order: one array if every
        face has ``k`` vertices, otherwise a list of 1-D arrays.

    Raises
    ------
    MeshFileError
        The file is missing or unreadable, is not UTF-8 text, holds no faces,
        or has a malformed ``v`` or ``f`` line, a non-finite coordinate, a
        face with fewer than 3 vertices, index 0 or an index out of range. The
        message starts with ``file:line:``.
    """
    name, data = _read_bytes(path)
    _check_text(name, data)
    data = _normalize_newlines(data)
    if b"\\" not in data or b"\\\n" not in data:
        try:
            return _obj_fast(data)
        except (_Fallback, ValueError, IndexError):
            pass
    return _obj_reference(name, data)


def read_obj(path):
    """Read a Wavefront OBJ file into a :class:`~halfedge.SurfaceMesh`.

    See :func:`read_obj_arrays` for what is accepted.

    Parameters
    ----------
    path : str or os.PathLike
        The file to read.

    Returns
    -------
    SurfaceMesh
        The mesh, with vertices and faces in file order.

    Raises
    ------
    MeshFileError
        The file cannot be read or parsed (message ``file:line: problem``).
    MeshError
        The faces do not form a manifold mesh (e.g. ``NonManifoldEdgeError``);
        the message starts with the file name.
    """
    vertices, faces = read_obj_arrays(path)
    return _to_mesh(_name(path), vertices, faces)


def write_obj(path, mesh) -> None:
    """Write a mesh as a Wavefront OBJ file (``v`` and ``f`` lines only).

    Coordinates are written in shortest round-trip form (``repr``), so
    reading the file back gives exactly the same positions.

    Parameters
    ----------
    path : str or os.PathLike
        The file to write (overwritten).
    mesh : SurfaceMesh
        The mesh; ``mesh.positions`` (V, 3) and ``mesh.fv_indices()`` (F, kmax),
        padded with -1 for mixed polygon sizes, are written.

    Raises
    ------
    MeshFileError
        The file cannot be written.
    """
    positions, flat, sizes = _faces_of(mesh)
    text = (
        f"# pyhalfedge: {positions.shape[0]} vertices, {sizes.size} faces\n"
        + _format_floats(positions, "v ")
        + _format_rows(flat + 1, sizes, "f ")
    )
    _write_bytes(path, text.encode("ascii"))


# -------------------------------------------------------------------- OFF
_OFF_KEYWORD = re.compile(rb"(ST)?(C)?(N)?(4)?(n)?OFF\Z")


def _iter_lines(data: bytes):
    """The lines of ``data`` one by one, without splitting all of it."""
    position = 0
    while position < len(data):
        end = data.find(b"\n", position)
        if end < 0:
            end = len(data)
        yield data[position:end]
        position = end + 1


def _off_header(name: str, lines) -> Tuple[int, int, int, int]:
    """Parse the OFF header at the top of the iterable ``lines``.

    Returns (n_vertices, n_faces, n_coordinates, index of the first body line).
    """
    numbered = ((i, line.split()) for i, line in enumerate(lines))
    numbered = ((i, tokens) for i, tokens in numbered if tokens)
    try:
        i, tokens = next(numbered)
    except StopIteration:
        raise MeshFileError(f"{name}: empty file (no OFF header)") from None
    coordinates = 3
    match = _OFF_KEYWORD.match(tokens[0])
    if match:
        tokens = tokens[1:]
        if tokens and tokens[0].upper() == b"BINARY":
            raise MeshFileError(f"{name}:{i + 1}: binary OFF files are not supported")
        homogeneous, n_dim = match.group(4), match.group(5)
        if n_dim:
            if not tokens:
                i, tokens = next(numbered, (i, []))
            if not tokens or tokens[0] != b"3":
                raise MeshFileError(f"{name}:{i + 1}: only 3-dimensional nOFF files are supported")
            tokens = tokens[1:]
        if homogeneous:
            coordinates = 4
        if not tokens:
            i, tokens = next(numbered, (i, []))
    elif tokens[0].endswith(b"OFF"):
        raise MeshFileError(f"{name}:{i + 1}: unknown OFF variant {tokens[0].decode('utf-8', 'replace')!r}")
    try:
        if len(tokens) not in (2, 3):
            raise ValueError
        counts = [_int(t) for t in tokens]
        if min(counts) < 0:
            raise ValueError
    except ValueError:
        raise MeshFileError(
            f"{name}:{i + 1}: expected the counts 'vertices faces edges', got {_quote(b' '.join(tokens))}"
        ) from None
    return counts[0], counts[1], coordinates, i + 1


def _off_fast(data: bytes, offset: int, n_vertices: int, n_faces: int, coordinates: int) -> MeshArrays:
    """Vectorized OFF body parser (lines from ``offset`` on); raises ``_Fallback`` if unsure."""
    buf, starts, ends = _line_table(data)
    nonblank = np.maximum.reduceat(buf, starts) > 32
    nonblank[:offset] = False
    body = np.flatnonzero(nonblank)
    if body.size != n_vertices + n_faces or n_faces == 0:
        raise _Fallback
    if n_vertices:
        vertices = _float_table(buf, starts, ends, body[:n_vertices], coordinates)[:, :3]
        if not np.isfinite(vertices).all():
            raise _Fallback
        vertices = np.ascontiguousarray(vertices)
    else:
        vertices = np.empty((0, 3))
    flat, sizes = _counted_lists(*_line_numbers(buf, starts, ends, body[n_vertices:], np.int64))
    if (sizes < 3).any() or flat.min() < 0 or flat.max() >= n_vertices:
        raise _Fallback
    return vertices, _split_faces(flat, sizes)


def _off_reference(name: str, lines: List[bytes], offset: int, n_vertices: int, n_faces: int,
                   coordinates: int, header_line: int) -> MeshArrays:
    """Line-by-line OFF body parser (``lines[offset:]``), naming the line of any error."""
    vertices: List[Tuple[float, float, float]] = []
    faces: List[List[int]] = []
    last = offset  # the last non-blank line
    for number, line in enumerate(lines[offset:], start=offset + 1):
        tokens = line.split()
        if not tokens:
            continue
        last = number
        if len(vertices) < n_vertices:
            try:
                if len(tokens) < coordinates:
                    raise ValueError
                xyz = tuple(_float(t) for t in tokens[:3])
            except ValueError:
                raise MeshFileError(f"{name}:{number}: malformed vertex line {_quote(line)}") from None
            if not all(np.isfinite(xyz)):
                raise MeshFileError(f"{name}:{number}: non-finite vertex coordinate in {_quote(line)}")
            vertices.append(xyz)
        elif len(faces) < n_faces:
            try:
                size = _int(tokens[0])
                if size < 0 or len(tokens) < size + 1:
                    raise ValueError
                face = [_int(t) for t in tokens[1 : size + 1]]
            except ValueError:
                raise MeshFileError(
                    f"{name}:{number}: malformed face line {_quote(line)} (expected 'k i1 ... ik')"
                ) from None
            if size < 3:
                raise MeshFileError(
                    f"{name}:{number}: face with {size} vertices (a face needs at least 3)"
                )
            for index in face:
                if not 0 <= index < n_vertices:
                    raise MeshFileError(
                        f"{name}:{number}: face index {index} out of range "
                        f"(file has {n_vertices} vertices)"
                    )
            faces.append(face)
        else:
            raise MeshFileError(
                f"{name}:{number}: unexpected data after the {n_faces} faces announced on line "
                f"{header_line}: {_quote(line)}"
            )
    if n_faces == 0:
        raise MeshFileError(f"{name}:{header_line}: the header announces no faces")
    if len(faces) < n_faces:
        what = (
            f"{len(vertices)} of {n_vertices} vertices"
            if len(vertices) < n_vertices
            else f"{len(faces)} of {n_faces} faces"
        )
        raise MeshFileError(
            f"{name}:{last}: file ends after {what} (announced on line {header_line})"
        )
    positions = np.array(vertices, dtype=np.float64).reshape(-1, 3)
    return positions, _faces_from_lists(faces)


def read_off_arrays(path) -> MeshArrays:
    """Read an OFF (Object File Format) file into raw arrays.

    The header keyword ``OFF`` (or a variant such as ``COFF``, ``NOFF``,
    ``CNOFF``, ``STOFF``, ``4OFF``, 3-dimensional ``nOFF``) is optional; the
    counts ``V F [E]`` may follow it on the same line. Vertex lines hold
    ``x y z`` followed by ignored extra columns (normals, colours, texture
    coordinates; for ``4OFF`` the 4th coordinate ``w`` is ignored). Face
    lines are ``k i1 ... ik`` (0-based), optionally followed by an ignored
    colour. Comments (``#``) and blank lines are allowed anywhere. Binary
    OFF is not supported.

    Parameters
    ----------
    path : str or os.PathLike
        The file to read.

    Returns
    -------
    vertices : (V, 3) numpy.ndarray of float64
        Vertex positions in file order.
    faces : (F, k) numpy.ndarray of int64, or list of F numpy.ndarray of int64
        0-based vertex indices of each face: one array if every face has
        ``k`` vertices, otherwise a list of 1-D arrays.

    Raises
    ------
    MeshFileError
        The file is missing, not text, has a bad header, a malformed or
        out-of-range line, fewer or more lines than the header announces, or
        no faces. The message starts with ``file:line:``.
    """
    name, data = _read_bytes(path)
    _check_text(name, data)
    data = _normalize_newlines(data)
    if b"#" in data:
        data = _COMMENT.sub(b"", data)
    n_vertices, n_faces, coordinates, offset = _off_header(name, _iter_lines(data))
    try:
        return _off_fast(data, offset, n_vertices, n_faces, coordinates)
    except (_Fallback, ValueError, IndexError):
        lines = data.split(b"\n")
        return _off_reference(name, lines, offset, n_vertices, n_faces, coordinates, offset)


def read_off(path):
    """Read an OFF file into a :class:`~halfedge.SurfaceMesh`.

    See :func:`read_off_arrays` for what is accepted.

    Parameters
    ----------
    path : str or os.PathLike
        The file to read.

    Returns
    -------
    SurfaceMesh
        The mesh, with vertices and faces in file order.

    Raises
    ------
    MeshFileError
        The file cannot be read or parsed (message ``file:line: problem``).
    MeshError
        The faces do not form a manifold mesh; the message starts with the
        file name.
    """
    vertices, faces = read_off_arrays(path)
    return _to_mesh(_name(path), vertices, faces)


def write_off(path, mesh) -> None:
    """Write a mesh as an ASCII OFF file.

    Coordinates are written in shortest round-trip form (``repr``), so
    reading the file back gives exactly the same positions.

    Parameters
    ----------
    path : str or os.PathLike
        The file to write (overwritten).
    mesh : SurfaceMesh
        The mesh; ``mesh.positions`` (V, 3) and ``mesh.fv_indices()`` (F, kmax)
        without the -1 padding are written.

    Raises
    ------
    MeshFileError
        The file cannot be written.
    """
    positions, flat, sizes = _faces_of(mesh)
    with_sizes = np.insert(flat, np.cumsum(sizes) - sizes, sizes)
    text = (
        f"OFF\n{positions.shape[0]} {sizes.size} {int(getattr(mesh, 'n_edges', 0))}\n"
        + _format_floats(positions, "")
        + _format_rows(with_sizes, sizes + 1, "")
    )
    _write_bytes(path, text.encode("ascii"))


# -------------------------------------------------------------------- PLY
_PLY_TYPES = {
    b"char": "i1", b"int8": "i1",
    b"uchar": "u1", b"uint8": "u1",
    b"short": "i2", b"int16": "i2",
    b"ushort": "u2", b"uint16": "u2",
    b"int": "i4", b"int32": "i4",
    b"uint": "u4", b"uint32": "u4",
    b"float": "f4", b"float32": "f4",
    b"double": "f8", b"float64": "f8",
}
_PLY_FORMATS = {b"ascii": None, b"binary_little_endian": "<", b"binary_big_endian": ">"}
_PLY_INDEX_NAMES = (b"vertex_indices", b"vertex_index")


class _PlyProperty:
    __slots__ = ("name", "type", "count_type")

    def __init__(self, name: bytes, type_: str, count_type: str | None):
        self.name, self.type, self.count_type = name, type_, count_type


class _PlyElement:
    __slots__ = ("name", "count", "properties", "line")

    def __init__(self, name: bytes, count: int, line: int):
        self.name, self.count, self.properties, self.line = name, count, [], line

    def label(self) -> str:
        return self.name.decode("ascii", "replace")


def _ply_header(name: str, data: bytes):
    """Parse a PLY header: (format endian or None, elements, body offset, header line count)."""
    if not data.startswith(b"ply"):
        raise MeshFileError(f"{name}:1: not a PLY file (does not start with 'ply')")
    end = re.search(rb"(?:^|\n)end_header[ \t]*\r?\n", data[:1 << 20])
    if end is None:
        if re.search(rb"(?:^|\n)end_header[ \t]*\r?\Z", data[:1 << 20]):
            end_offset = len(data)
        else:
            raise MeshFileError(f"{name}: PLY header has no 'end_header' line")
    else:
        end_offset = end.end()
    header = data[:end_offset]
    endian = "missing"
    elements: List[_PlyElement] = []
    lines = header.replace(b"\r\n", b"\n").split(b"\n")
    for number, line in enumerate(lines, start=1):
        tokens = line.split()
        if not tokens or tokens[0] in (b"comment", b"obj_info", b"ply", b"end_header"):
            if number == 1 and tokens != [b"ply"]:
                raise MeshFileError(f"{name}:1: not a PLY file (first line is {_quote(line)})")
            continue
        try:
            if tokens[0] == b"format":
                if len(tokens) != 3 or tokens[1] not in _PLY_FORMATS:
                    raise ValueError
                endian = _PLY_FORMATS[tokens[1]]
            elif tokens[0] == b"element":
                if len(tokens) != 3:
                    raise ValueError
                count = _int(tokens[2])
                if count < 0:
                    raise ValueError
                elements.append(_PlyElement(tokens[1], count, number))
            elif tokens[0] == b"property":
                if not elements:
                    raise MeshFileError(f"{name}:{number}: property before any element")
                if tokens[1] == b"list":
                    if len(tokens) != 5:
                        raise ValueError
                    count_type, type_ = _PLY_TYPES[tokens[2]], _PLY_TYPES[tokens[3]]
                    if count_type[0] == "f":
                        raise ValueError
                    elements[-1].properties.append(_PlyProperty(tokens[4], type_, count_type))
                else:
                    if len(tokens) != 3:
                        raise ValueError
                    elements[-1].properties.append(_PlyProperty(tokens[2], _PLY_TYPES[tokens[1]], None))
            else:
                raise ValueError
        except (ValueError, KeyError, IndexError):
            raise MeshFileError(f"{name}:{number}: malformed PLY header line {_quote(line)}") from None
    if endian == "missing":
        raise MeshFileError(f"{name}: PLY header has no 'format' line")
    return endian, elements, end_offset, len(lines) - 1


def _ply_targets(name: str, elements: List[_PlyElement]):
    """The vertex element with its x, y, z property indices and the face element with its list."""
    by_name = {element.name: element for element in elements}
    vertex, face = by_name.get(b"vertex"), by_name.get(b"face")
    if vertex is None:
        raise MeshFileError(f"{name}: PLY header has no 'vertex' element")
    names = [p.name for p in vertex.properties]
    try:
        xyz = [names.index(axis) for axis in (b"x", b"y", b"z")]
    except ValueError:
        raise MeshFileError(
            f"{name}:{vertex.line}: PLY vertex element lacks one of the properties x, y, z"
        ) from None
    if any(vertex.properties[i].count_type for i in xyz):
        raise MeshFileError(f"{name}:{vertex.line}: PLY vertex x, y, z must not be lists")
    if face is None or face.count == 0:
        raise MeshFileError(f"{name}: no faces (PLY file has no 'face' element or it is empty)")
    lists = [i for i, p in enumerate(face.properties) if p.name in _PLY_INDEX_NAMES and p.count_type]
    if not lists:
        raise MeshFileError(
            f"{name}:{face.line}: PLY face element has no list property 'vertex_indices' or 'vertex_index'"
        )
    if face.properties[lists[0]].type[0] == "f":
        raise MeshFileError(f"{name}:{face.line}: PLY face vertex indices must be integers")
    return vertex, xyz, face, lists[0]


def _check_ply_faces(name: str, flat: np.ndarray, sizes: np.ndarray, n_vertices: int,
                     line_of_face=None) -> None:
    """Raise naming the first face with fewer than 3 vertices or an index out of range."""
    small = np.flatnonzero(sizes < 3)
    bad_index = np.flatnonzero((flat < 0) | (flat >= n_vertices))
    first_face = np.searchsorted(np.cumsum(sizes), bad_index[0], side="right") if bad_index.size else None
    if small.size and (first_face is None or small[0] <= first_face):
        f = int(small[0])
        where = f"{name}:{line_of_face(f)}:" if line_of_face else f"{name}: face {f}:"
        raise MeshFileError(f"{where} face with {int(sizes[f])} vertices (a face needs at least 3)")
    if first_face is not None:
        f = int(first_face)
        where = f"{name}:{line_of_face(f)}:" if line_of_face else f"{name}: face {f}:"
        raise MeshFileError(
            f"{where} face index {int(flat[bad_index[0]])} out of range (file has {n_vertices} vertices)"
        )


def _ply_binary(name: str, data: bytes, offset: int, endian: str, elements, vertex, xyz, face, index,
                properties: bool = False):
    """Binary PLY body: positions, flat face indices, sizes and the extra columns of vertex and face."""
    vertices = faces = sizes = None
    columns = {id(vertex): [], id(face): []}
    for element in elements:
        wanted = element is vertex or element is face
        keep = (xyz if element is vertex else [index]) if wanted else []
        if all(p.count_type is None for p in element.properties):
            dtype = np.dtype([(f"p{i}", endian + p.type) for i, p in enumerate(element.properties)])
            size = dtype.itemsize * element.count
            if offset + size > len(data):
                raise MeshFileError(
                    f"{name}: file is truncated inside element '{element.label()}' "
                    f"(needs {size} bytes at offset {offset}, {len(data) - offset} remain)"
                )
            if wanted:
                rows = np.frombuffer(data, dtype=dtype, count=element.count, offset=offset)
                values = [rows[f"p{i}"] for i in range(len(element.properties))]
            offset += size
        else:
            values, offset = _ply_binary_lists(name, data, offset, endian, element, want=wanted)
        if not wanted:
            continue
        if element is vertex:
            vertices = np.stack([values[i] for i in xyz], axis=1).astype(np.float64)
        else:
            sizes, faces = values[index]
        if properties:
            for i, p in enumerate(element.properties):
                if i not in keep:
                    column = _ply_column(name, element, p, values[i])
                    if column is not None:
                        columns[id(element)].append(column)
    if data[offset:].strip():
        raise MeshFileError(
            f"{name}: {len(data) - offset} bytes of unexpected data after the last PLY element"
        )
    return vertices, faces.astype(np.int64), sizes, columns[id(vertex)], columns[id(face)]


def _ply_binary_lists(name: str, data: bytes, offset: int, endian: str, element, want: bool):
    """Read (or skip) a binary element with list properties.

    Returns a list, per property, of the values (scalars: (n,) array; lists:
    (sizes (n,), flat values)), and the offset after the element.
    """
    props = element.properties
    n = element.count
    # First try: every row has the list lengths of the first row.
    lengths = []
    position = offset
    try:
        for p in props:
            if p.count_type is None:
                position += np.dtype(p.type).itemsize
                lengths.append(None)
            else:
                (length,) = np.frombuffer(data, endian + p.count_type, 1, position)
                if length < 0:
                    raise ValueError
                position += np.dtype(p.count_type).itemsize + int(length) * np.dtype(p.type).itemsize
                lengths.append(int(length))
        if position > len(data):  # the first row's declared lengths run past the file: check before allocating
            lengths = None
    except ValueError:
        lengths = None
    if n and lengths is not None:
        fields = []
        for i, (p, length) in enumerate(zip(props, lengths)):
            if p.count_type is None:
                fields.append((f"p{i}", endian + p.type))
            else:
                fields.append((f"n{i}", endian + p.count_type))
                fields.append((f"p{i}", endian + p.type, (length,)))
        dtype = np.dtype(fields)
        if offset + dtype.itemsize * n <= len(data):
            rows = np.frombuffer(data, dtype=dtype, count=n, offset=offset)
            if all(length is None or (rows[f"n{i}"] == length).all() for i, length in enumerate(lengths)):
                out = []
                for i, (p, length) in enumerate(zip(props, lengths)):
                    if length is None:
                        out.append(rows[f"p{i}"] if want else None)
                    else:
                        values = rows[f"p{i}"].reshape(-1) if want else None
                        out.append((np.full(n, length, dtype=np.int64), values))
                return out, offset + dtype.itemsize * n
    # General case: walk the rows one by one.
    scalars = {i: [] for i, p in enumerate(props) if p.count_type is None}
    list_sizes = {i: [] for i, p in enumerate(props) if p.count_type is not None}
    list_values = {i: [] for i in list_sizes}
    steps = [
        (i, p.count_type and struct.Struct(endian + _STRUCT[p.count_type]), np.dtype(endian + p.type))
        for i, p in enumerate(props)
    ]
    size = len(data)
    for row in range(n):
        for i, counter, dtype in steps:
            if counter is None:
                if offset + dtype.itemsize > size:
                    break
                if want:
                    scalars[i].append(offset)
                offset += dtype.itemsize
            else:
                if offset + counter.size > size:
                    break
                (length,) = counter.unpack_from(data, offset)
                offset += counter.size
                end = offset + length * dtype.itemsize
                if length < 0 or end > size:
                    break
                if want:
                    list_sizes[i].append(length)
                    list_values[i].append(data[offset:end])
                offset = end
        else:
            continue
        raise MeshFileError(
            f"{name}: file is truncated inside element '{element.label()}' (row {row} of {n})"
        )
    out = []
    for i, p in enumerate(props):
        if not want:
            out.append(None)
        elif p.count_type is None:
            dtype = np.dtype(endian + p.type)
            out.append(np.array([np.frombuffer(data, dtype, 1, o)[0] for o in scalars[i]], dtype=dtype))
        else:
            values = np.frombuffer(b"".join(list_values[i]), dtype=endian + p.type)
            out.append((np.array(list_sizes[i], dtype=np.int64), values))
    return out, offset


_STRUCT = {"i1": "b", "u1": "B", "i2": "h", "u2": "H", "i4": "i", "u4": "I"}


# ------------------------------------------------------------ PLY properties
#: PLY type code -> the type name written in headers (and shown in messages).
_PLY_TYPE_NAMES = {"i1": "char", "u1": "uchar", "i2": "short", "u2": "ushort",
                   "i4": "int", "u4": "uint", "f4": "float", "f8": "double"}
#: Attributes stored as conventional PLY property names (as OpenMesh writes them), longest first.
_PLY_NAMED_VECTORS = {
    "normal": (("nx", "ny", "nz"),),
    "color": (("red", "green", "blue", "alpha"), ("red", "green", "blue")),
}
_PLY_INDEXED = re.compile(r"(.+)_0\Z")
_PLY_NAME = re.compile(r"[!-~]+\Z")  # one header token: printable ASCII, no whitespace
_PLY_RESERVED = {"vertex": ("x", "y", "z"), "face": tuple(n.decode() for n in _PLY_INDEX_NAMES)}


def _ply_native(values: np.ndarray, type_: str) -> np.ndarray:
    """A native-endian, contiguous copy of file values of PLY type code ``type_``."""
    return np.array(values, dtype=np.dtype(type_), copy=True)


def _ply_column(name: str, element, prop, values):
    """One extra property as (property name, (n,) or (n, k) array), or None for a ragged list."""
    label = prop.name.decode("ascii", "replace")
    if prop.count_type is None:
        return label, _ply_native(values, prop.type)
    sizes, flat = values
    k = int(sizes[0]) if sizes.size else 0
    if sizes.size and (sizes != k).any():
        warnings.warn(
            f"{name}: {element.label()} list property '{label}' has rows of {int(sizes.min())} to "
            f"{int(sizes.max())} values: not read into {element.label()}_data (only lists of one "
            "length make an (n, k) array)", stacklevel=4)
        return None
    return label, _ply_native(flat, prop.type).reshape(sizes.size, k)


def _is_run(columns, i: int, names) -> bool:
    """Whether ``columns[i:]`` starts with the scalar properties ``names``, in order, of one type."""
    if i + len(names) > len(columns):
        return False
    first = columns[i][1].dtype
    return all(columns[i + j][0] == n and columns[i + j][1].ndim == 1 and columns[i + j][1].dtype == first
               for j, n in enumerate(names))


def _group_ply_columns(columns):
    """File columns -> attributes: [(attribute name, array, the property names it came from)].

    ``nx ny nz`` make ``normal`` (n, 3); ``red green blue [alpha]`` make ``color``
    (n, 3) or (n, 4); ``name_0 .. name_{k-1}`` (consecutive, one type) make
    ``name`` (n, k); every other property is a scalar (n,) (or (n, k) for a list).
    """
    out = []
    i = 0
    while i < len(columns):
        label, values = columns[i]
        names = None
        if values.ndim == 1:
            for attribute, choices in _PLY_NAMED_VECTORS.items():
                names = next((c for c in choices if _is_run(columns, i, c)), None)
                if names is not None:
                    break
            else:
                match = _PLY_INDEXED.match(label)
                if match:
                    attribute, base, k = match.group(1), match.group(1), 1
                    while _is_run(columns, i, [f"{base}_{j}" for j in range(k + 1)]):
                        k += 1
                    names = tuple(f"{base}_{j}" for j in range(k))
        if names is None:
            out.append((label, values, (label,)))
            i += 1
        else:
            out.append((attribute, np.stack([c[1] for c in columns[i:i + len(names)]], axis=1), names))
            i += len(names)
    return out


def _ply_attributes(name: str, element, columns) -> dict:
    """The ``{attribute name: array}`` of an element's extra columns; two sources of one name raise."""
    attributes, sources = {}, {}
    for attribute, values, names in _group_ply_columns(columns):
        if attribute in attributes:
            raise MeshFileError(
                f"{name}:{element.line}: PLY {element.label()} properties {' '.join(sources[attribute])} and "
                f"{' '.join(names)} would both be {element.label()}_data[{attribute!r}]"
            )
        attributes[attribute], sources[attribute] = values, names
    return attributes


def _ply_property_type(name: str, what: str, values: np.ndarray):
    """The PLY type code of an attribute array and the array to write (64-bit ints narrowed, checked)."""
    kind, size = values.dtype.kind, values.dtype.itemsize
    if kind == "b":
        return "u1", values.astype(np.uint8)
    if kind == "f" and size in (4, 8):
        return f"f{size}", values
    if kind in "iu" and size <= 4:
        return f"{kind}{size}", values
    if kind in "iu":
        narrow = np.dtype(f"{kind}4")
        info = np.iinfo(narrow)
        outside = (values < info.min) | (values > info.max)
        if outside.any():
            where = np.argwhere(outside)[0]
            raise MeshFileError(
                f"{name}: {what} has the value {values[tuple(where)]} in row {int(where[0])}, outside the "
                f"range of a PLY {_PLY_TYPE_NAMES[narrow.str[1:]]} ({info.min}..{info.max}; PLY has no "
                "64-bit integers)"
            )
        return narrow.str[1:], values.astype(narrow)
    raise MeshFileError(
        f"{name}: {what} has dtype {values.dtype}, which PLY cannot store (PLY properties are "
        "int8..int32, uint8..uint32, float32 or float64; bool is written as uchar)"
    )


def _ply_write_columns(name: str, element: str, store, count: int):
    """The PLY columns of one attribute store: [(property name, type code, (n,) array)].

    Raises naming the attribute when one cannot be written so that reading the
    file gives it back under the same name and shape.
    """
    columns, expected = [], []
    for attribute in store:
        what = f"{element} attribute {attribute!r}"
        values = np.asarray(store[attribute])
        if values.ndim == 0 or values.shape[0] != count:
            got = "a scalar" if values.ndim == 0 else f"{values.shape[0]} rows"
            raise MeshFileError(f"{name}: {what} needs one row per {element} ({count} rows), got {got}")
        if values.ndim > 2 or (values.ndim == 2 and values.shape[1] == 0):
            raise MeshFileError(
                f"{name}: {what} has shape {values.shape}: PLY stores scalars (n,) and vectors (n, k >= 1)"
            )
        if not _PLY_NAME.match(attribute):
            raise MeshFileError(
                f"{name}: {what} cannot be a PLY property name (one word of printable ASCII, no spaces)"
            )
        type_, values = _ply_property_type(name, what, values)
        if values.ndim == 1:
            names = (attribute,)
        else:
            k = values.shape[1]
            names = next((c for c in _PLY_NAMED_VECTORS.get(attribute, ()) if len(c) == k),
                         tuple(f"{attribute}_{j}" for j in range(k)))
        for j, label in enumerate(names):
            columns.append((label, type_, values if values.ndim == 1 else values[:, j]))
        expected.append((attribute, values.shape[1:], values.dtype.str[1:]))
    labels = [c[0] for c in columns]
    for label in labels:
        if label in _PLY_RESERVED[element] or labels.count(label) > 1:
            owner = next(a for a, *_ in expected if label == a or label.startswith(a + "_")
                         or label in sum(_PLY_NAMED_VECTORS.get(a, ()), ()))
            clash = "is reserved for the mesh" if label in _PLY_RESERVED[element] else "is written twice"
            raise MeshFileError(f"{name}: {element} attribute {owner!r}: PLY property '{label}' {clash}")
    back = [(a, v.shape[1:], v.dtype.str[1:])
            for a, v, _ in _group_ply_columns([(c[0], c[2][:0].astype(c[1])) for c in columns])]
    if back != expected:
        wrong = next(e for e in expected if e not in back)
        raise MeshFileError(
            f"{name}: {element} attribute {wrong[0]!r} would not read back as itself: the PLY properties "
            f"{' '.join(labels)} read as {', '.join(a for a, *_ in back)} (a scalar named like 'name_0' "
            "or 'nx' is taken for a vector: rename it)"
        )
    return columns


def _ply_property_lines(columns) -> str:
    """``property TYPE NAME`` header lines."""
    return "".join(f"property {_PLY_TYPE_NAMES[type_]} {label}\n" for label, type_, _ in columns)


def _ascii_text(columns, count: int) -> str:
    """One text line per row of 1-D columns: floats in shortest round-trip form, integers as such.

    float32 values are written as their exact float64 value, which reads back to the same float32.
    """
    if count == 0:
        return ""
    line = " ".join("%r" if values.dtype.kind == "f" else "%d" for values in columns) + "\n"
    if all(values.dtype.kind == "f" for values in columns):
        flat = np.column_stack([values.astype(np.float64) for values in columns]).ravel().tolist()
    else:
        table = np.empty((count, len(columns)), dtype=object)
        for j, values in enumerate(columns):
            table[:, j] = values.astype(np.float64 if values.dtype.kind == "f" else np.int64).tolist()
        flat = table.ravel().tolist()
    return (line * count) % tuple(flat)


def _write_ply_ascii(header: bytes, positions, vertex_columns, flat, sizes, face_columns) -> bytes:
    vertex_text = _ascii_text([positions[:, 0], positions[:, 1], positions[:, 2]]
                              + [c[2] for c in vertex_columns], positions.shape[0])
    with_sizes = np.insert(flat, np.cumsum(sizes) - sizes, sizes)
    face_text = _format_rows(with_sizes, sizes + 1, "")
    if face_columns:
        extra = _ascii_text([c[2] for c in face_columns], sizes.size).split("\n")
        face_text = "".join(map("{} {}\n".format, face_text.split("\n")[:-1], extra))
    return header + (vertex_text + face_text).encode("ascii")


def _record(columns, count: int, lead=()):
    """A little-endian structured array holding ``lead`` fields then the columns."""
    dtype = np.dtype(list(lead) + [(f"p{j}", "<" + type_) for j, (_, type_, _) in enumerate(columns)])
    rows = np.empty(count, dtype=dtype)
    for j, (_, _, values) in enumerate(columns):
        rows[f"p{j}"] = values
    return rows


def _write_ply_binary(header: bytes, positions, vertex_columns, flat, sizes, face_columns, wide: bool) -> bytes:
    vertex_rows = _record(vertex_columns, positions.shape[0], [("x", "<f8"), ("y", "<f8"), ("z", "<f8")])
    vertex_rows["x"], vertex_rows["y"], vertex_rows["z"] = positions.T
    if not wide and sizes.size and (sizes == sizes[0]).all():
        k = int(sizes[0])
        face_rows = _record(face_columns, sizes.size, [("n", "u1"), ("i", "<i4", (k,))])
        face_rows["n"] = k
        face_rows["i"] = flat.reshape(-1, k)
        return header + vertex_rows.tobytes() + face_rows.tobytes()
    # rows of different lengths: count, indices and extra columns scattered into one byte array
    count_size = 4 if wide else 1
    extra = (_record(face_columns, sizes.size).view(np.uint8).reshape(sizes.size, -1) if face_columns
             else np.empty((sizes.size, 0), dtype=np.uint8))
    row_size = count_size + 4 * sizes + extra.shape[1]
    row_start = np.cumsum(row_size) - row_size
    out = np.empty(int(row_size.sum()), dtype=np.uint8)
    counts = sizes.astype("<i4" if wide else "u1").view(np.uint8).reshape(sizes.size, count_size)
    out[row_start[:, None] + np.arange(count_size)] = counts
    index_bytes = 4 * sizes
    first = np.repeat(row_start + count_size - (np.cumsum(index_bytes) - index_bytes), index_bytes)
    out[first + np.arange(int(index_bytes.sum()))] = flat.astype("<i4").view(np.uint8)
    out[(row_start + count_size + index_bytes)[:, None] + np.arange(extra.shape[1])] = extra
    return header + vertex_rows.tobytes() + out.tobytes()


# ------------------------------------------------------------ PLY ASCII bodies
_INT_BYTES = np.zeros(256, dtype=bool)
_INT_BYTES[list(b"0123456789+-")] = True


def _ply_ascii(name: str, data: bytes, offset: int, header_lines: int, elements, vertex, xyz, face, index):
    _check_text(name, data)
    body = _normalize_newlines(data[offset:])
    try:
        return _ply_ascii_fast(body, elements, vertex, xyz, face, index)
    except (_Fallback, ValueError, IndexError):
        lines = body.split(b"\n")
        return _ply_ascii_reference(name, lines, header_lines, elements, vertex, xyz, face, index)


def _ply_table(buf, starts, ends, which, types) -> np.ndarray:
    """Rows of ``len(types)`` numbers, one row per line ``which``, as float64 (exact for every PLY int).

    ``types`` are the PLY type codes of the columns: a token of an integer
    column that is not written as an integer (``1.0``, ``1e3``) raises
    ``_Fallback``, as the reference parser rejects it.
    """
    width = len(types)
    chunk, line_start = _select_lines(buf, starts, ends, which)
    counts = _tokens_per_line(chunk, line_start)
    if not (counts == width).all():
        raise _Fallback
    integer = np.array([t[0] != "f" for t in types])
    if integer.any():
        blank = chunk <= 32
        token_start = ~blank
        token_start[1:] &= blank[:-1]
        odd = np.flatnonzero(~blank & ~_INT_BYTES[chunk])  # bytes that no integer token has
        token = np.searchsorted(np.flatnonzero(token_start), odd, side="right") - 1
        if integer[token % width].any():
            raise _Fallback
    values = _numbers(chunk.tobytes(), np.float64, width * which.size).reshape(which.size, width)
    return values


def _ply_fast_column(prop, values: np.ndarray):
    """A column of float64 numbers as the property's type; ``_Fallback`` when a value does not fit."""
    type_ = np.dtype(prop.type)
    if type_.kind == "f":
        with np.errstate(over="ignore"):
            converted = values.astype(type_)
        if (np.isfinite(values) & ~np.isfinite(converted)).any():
            raise _Fallback
        return prop.name.decode("ascii", "replace"), converted
    info = np.iinfo(type_)
    if (values < info.min).any() or (values > info.max).any():
        raise _Fallback
    return prop.name.decode("ascii", "replace"), values.astype(type_)


def _ply_ascii_fast(body: bytes, elements, vertex, xyz, face, index):
    """Vectorized ASCII PLY body parser (one element row per line); raises ``_Fallback`` if unsure.

    Takes vertices without list properties, and faces whose only list is the
    index list, with extra scalar properties when every face has the same size.
    """
    face_props = face.properties
    if (vertex.count == 0 or any(p.count_type for p in vertex.properties)
            or sum(1 for p in face_props if p.count_type) != 1):
        raise _Fallback
    buf, starts, ends = _line_table(body)
    rows = np.flatnonzero(np.maximum.reduceat(buf, starts) > 32)
    if rows.size != sum(element.count for element in elements):
        raise _Fallback
    position = 0
    vertex_columns, face_columns = [], []
    for element in elements:
        which = rows[position : position + element.count]
        position += element.count
        if element is vertex:
            table = _ply_table(buf, starts, ends, which, [p.type for p in vertex.properties])
            vertices = np.ascontiguousarray(table[:, xyz])
            vertex_columns = [_ply_fast_column(p, table[:, i]) for i, p in enumerate(vertex.properties)
                              if i not in xyz]
        elif element is face and len(face_props) == 1:
            values, counts = _line_numbers(buf, starts, ends, which, np.int64)
            flat, sizes = _counted_lists(values, counts)
            if not (sizes + 1 == counts).all():
                raise _Fallback
        elif element is face:
            # extra scalar properties: uniform faces only, read as one table
            first_line = body[starts[which[0]]:ends[which[0]]].split()
            try:
                k = int(first_line[index])
            except (ValueError, IndexError):
                raise _Fallback from None
            if not 0 <= k < len(first_line):  # a declared length beyond the row: the reference names the line
                raise _Fallback
            types = [p.type for p in face_props[:index]] + [face_props[index].count_type] \
                + [face_props[index].type] * k + [p.type for p in face_props[index + 1:]]
            table = _ply_table(buf, starts, ends, which, types)
            if not (table[:, index] == k).all():
                raise _Fallback
            flat = table[:, index + 1:index + 1 + k].astype(np.int64).ravel()
            sizes = np.full(which.size, k, dtype=np.int64)
            extra = [i for i in range(len(face_props)) if i != index]
            face_columns = [_ply_fast_column(face_props[i], table[:, i if i < index else i + k])
                            for i in extra]
    if (
        not np.isfinite(vertices).all()
        or (sizes < 3).any()
        or flat.min() < 0
        or flat.max() >= vertices.shape[0]
    ):
        raise _Fallback
    return vertices, flat, sizes, vertex_columns, face_columns


def _ply_value(name, number, line, element, prop, token: bytes, parse):
    """One ASCII value of a property, or an error naming the property and the line."""
    label = prop.name.decode("ascii", "replace")
    type_name = _PLY_TYPE_NAMES[prop.type]
    where = f"{name}:{number}: malformed '{element.label()}' row {_quote(line)}: property '{label}' ({type_name})"
    try:
        value = parse(token)
    except ValueError:
        kind = "a number" if parse is _float else "an integer"
        raise MeshFileError(f"{where} is {token.decode('utf-8', 'replace')!r}, not {kind}") from None
    if parse is _int:
        info = np.iinfo(prop.type)
        if not info.min <= value <= info.max:
            raise MeshFileError(f"{where} is {value}, outside {info.min}..{info.max}")
    elif prop.type == "f4" and np.isfinite(value) and abs(value) > float(np.finfo(np.float32).max):
        raise MeshFileError(f"{where} is {token.decode()}, too large for a float32")
    return value


def _ply_row(name, number, line, element):
    """The values of one ASCII row, per property (lists as Python lists); errors name the property."""
    tokens = line.split()
    values = []
    k = 0
    for p in element.properties:
        parse = _float if p.type[0] == "f" else _int
        if k >= len(tokens):
            raise MeshFileError(
                f"{name}:{number}: malformed '{element.label()}' row {_quote(line)}: the row ends before "
                f"property '{p.name.decode('ascii', 'replace')}' ({len(tokens)} values)"
            )
        if p.count_type is None:
            values.append(_ply_value(name, number, line, element, p, tokens[k], parse))
            k += 1
            continue
        length = _ply_value(name, number, line, element, _PlyProperty(p.name, p.count_type, None),
                            tokens[k], _int)
        items = tokens[k + 1 : k + 1 + length]
        if length < 0 or len(items) != length:
            raise MeshFileError(
                f"{name}:{number}: malformed '{element.label()}' row {_quote(line)}: list property "
                f"'{p.name.decode('ascii', 'replace')}' announces {length} values, {len(items)} given"
            )
        values.append([_ply_value(name, number, line, element, p, t, parse) for t in items])
        k += 1 + length
    if k != len(tokens):
        names = ", ".join(p.name.decode("ascii", "replace") for p in element.properties)
        raise MeshFileError(
            f"{name}:{number}: malformed '{element.label()}' row {_quote(line)}: {len(tokens)} values, "
            f"the header declares {k} ({names})"
        )
    return values


def _ply_ascii_reference(name, body, header_lines, elements, vertex, xyz, face, index):
    """Line-by-line ASCII PLY body parser, naming the line (and property) of any error."""
    numbered = ((n, line) for n, line in enumerate(body, start=header_lines + 1) if line.strip())
    vertices: List[Tuple[float, ...]] = []
    face_list: List[List[int]] = []
    face_numbers: List[int] = []
    rows = {id(vertex): [], id(face): []}
    number = header_lines
    for element in elements:
        for row in range(element.count):
            try:
                number, line = next(numbered)
            except StopIteration:
                raise MeshFileError(
                    f"{name}:{number}: file ends in element '{element.label()}' "
                    f"after {row} of {element.count} rows"
                ) from None
            if element is not vertex and element is not face:
                continue
            values = _ply_row(name, number, line, element)
            rows[id(element)].append(values)
            if element is vertex:
                xyz_values = tuple(float(values[i]) for i in xyz)
                if not all(np.isfinite(xyz_values)):
                    raise MeshFileError(f"{name}:{number}: non-finite vertex coordinate in {_quote(line)}")
                vertices.append(xyz_values)
            else:
                face_list.append(values[index])
                face_numbers.append(number)
    for number, line in numbered:
        raise MeshFileError(f"{name}:{number}: unexpected data after the last PLY element: {_quote(line)}")
    sizes = np.fromiter(map(len, face_list), dtype=np.int64, count=len(face_list))
    flat = np.fromiter((i for f in face_list for i in f), dtype=np.int64, count=int(sizes.sum()))
    _check_ply_faces(name, flat, sizes, len(vertices), line_of_face=face_numbers.__getitem__)
    columns = []
    for element, keep in ((vertex, xyz), (face, [index])):
        found = []
        for i, p in enumerate(element.properties):
            if i in keep:
                continue
            values = [r[i] for r in rows[id(element)]]
            if p.count_type is not None:
                lengths = np.fromiter(map(len, values), dtype=np.int64, count=len(values))
                flat_values = np.array([v for r in values for v in r], dtype=p.type)
                values = (lengths, flat_values)
            else:
                values = np.array(values, dtype=p.type)
            column = _ply_column(name, element, p, values)
            if column is not None:
                found.append(column)
        columns.append(found)
    return np.array(vertices, dtype=np.float64).reshape(-1, 3), flat, sizes, columns[0], columns[1]


def _read_ply(path, properties: bool):
    """Positions, faces, and (if ``properties``) the vertex and face attributes of a PLY file."""
    name, data = _read_bytes(path)
    endian, elements, offset, header_lines = _ply_header(name, data)
    vertex, xyz, face, index = _ply_targets(name, elements)
    if endian is None:
        vertices, flat, sizes, vertex_columns, face_columns = _ply_ascii(
            name, data, offset, header_lines, elements, vertex, xyz, face, index
        )
    else:
        vertices, flat, sizes, vertex_columns, face_columns = _ply_binary(
            name, data, offset, endian, elements, vertex, xyz, face, index, properties=properties
        )
        if not np.isfinite(vertices).all():
            bad = int(np.flatnonzero(~np.isfinite(vertices).all(axis=1))[0])
            raise MeshFileError(f"{name}: vertex {bad} has a non-finite coordinate")
    _check_ply_faces(name, flat, sizes, vertices.shape[0])
    if not properties:
        return name, vertices, _split_faces(flat, sizes), {}, {}
    return (name, vertices, _split_faces(flat, sizes), _ply_attributes(name, vertex, vertex_columns),
            _ply_attributes(name, face, face_columns))


def read_ply_arrays(path) -> MeshArrays:
    """Read a PLY (Stanford polygon) file into raw arrays.

    Formats ``ascii``, ``binary_little_endian`` and ``binary_big_endian`` are
    read. The ``vertex`` element must have properties ``x``, ``y``, ``z`` of
    any numeric type (float32 values are widened exactly to float64). The
    ``face`` element must have a list property ``vertex_indices`` or
    ``vertex_index`` of integers (any integer count type). Other properties
    are not returned (:func:`read_ply` reads them into the mesh's
    attributes), but in ASCII their values are checked against their types.
    Other elements (edges, materials, ...) are skipped, in ASCII and in
    binary. Comments and ``obj_info`` header lines are ignored.

    Parameters
    ----------
    path : str or os.PathLike
        The file to read.

    Returns
    -------
    vertices : (V, 3) numpy.ndarray of float64
        Vertex positions in file order.
    faces : (F, k) numpy.ndarray of int64, or list of F numpy.ndarray of int64
        0-based vertex indices of each face: one array if every face has
        ``k`` vertices, otherwise a list of 1-D arrays.

    Raises
    ------
    MeshFileError
        The file is missing, has a malformed header, lacks the vertex or face
        element, is truncated, has trailing data, a value that its property's
        type cannot hold, a face with fewer than 3 vertices or an index out of
        range. ASCII errors name the line (and the property); binary errors
        name the face.
    """
    _, vertices, faces, _, _ = _read_ply(path, properties=False)
    return vertices, faces


def read_ply(path):
    """Read a PLY file into a :class:`~halfedge.SurfaceMesh`, with its vertex and face properties.

    See :func:`read_ply_arrays` for what is accepted. Every vertex property
    other than ``x y z`` goes into ``mesh.vertex_data``, every face property
    other than the index list into ``mesh.face_data``, with the file's type
    (``char`` .. ``uint`` as int8 .. uint32, ``float`` as float32, ``double``
    as float64) and these names:

    * ``nx ny nz`` (consecutive, one type): ``"normal"``, shape (n, 3);
    * ``red green blue [alpha]``: ``"color"``, shape (n, 3) or (n, 4), in the
      file's type (OpenMesh writes ``uchar`` 0..255);
    * ``name_0 name_1 .. name_{k-1}`` (consecutive, one type): ``"name"``,
      shape (n, k);
    * a list property whose rows all have ``k`` values: its name, (n, k)
      (lists of varying length are skipped with a warning);
    * any other property: its name, shape (n,).

    This is what :func:`write_ply` writes, so attributes round-trip.

    Parameters
    ----------
    path : str or os.PathLike
        The file to read.

    Returns
    -------
    SurfaceMesh
        The mesh, with vertices and faces in file order, and
        ``vertex_data`` / ``face_data`` filled from the file's properties.

    Raises
    ------
    MeshFileError
        The file cannot be read or parsed, or two properties would give the
        same attribute name (e.g. ``normal`` and ``nx ny nz``).
    MeshError
        The faces do not form a manifold mesh; the message starts with the
        file name.

    Examples
    --------
    >>> import halfedge as he
    >>> mesh = he.shapes.tetrahedron()
    >>> mesh.vertex_data["u"] = [0.0, 1.0, 2.0, 3.0]
    >>> he.write_ply("t.ply", mesh)                       # doctest: +SKIP
    >>> back = he.read_ply("t.ply")                       # doctest: +SKIP
    >>> back.vertex_data["u"]                             # doctest: +SKIP
    array([0., 1., 2., 3.])
    """
    name, vertices, faces, vertex_attributes, face_attributes = _read_ply(path, properties=True)
    mesh = _to_mesh(name, vertices, faces)
    for attribute, values in vertex_attributes.items():
        mesh.vertex_data[attribute] = values
    for attribute, values in face_attributes.items():
        mesh.face_data[attribute] = values
    return mesh


def write_ply(path, mesh, binary: bool = True) -> None:
    """Write a mesh as a PLY file, with its vertex and face attributes as properties.

    Vertices are written as ``double`` x, y, z, then one property per column
    of each ``mesh.vertex_data`` array; faces as a list property
    ``vertex_indices`` (count ``uchar``, or ``int`` for faces of more than
    255 vertices; indices ``int``), then the ``mesh.face_data`` columns.
    Both encodings round-trip positions and attributes exactly (ASCII uses
    the shortest round-trip form, ``repr``, of each float64; float32 values
    are written as their exact float64 value).

    Attribute names and types in the file (what :func:`read_ply` reads back):

    * a scalar attribute ``name`` of shape (n,): property ``name``;
    * a vector attribute ``name`` of shape (n, k): properties ``name_0`` ..
      ``name_{k-1}``, except ``"normal"`` (n, 3), written ``nx ny nz``, and
      ``"color"`` (n, 3) or (n, 4), written ``red green blue [alpha]`` (as
      OpenMesh does; uint8 colours become ``uchar``, float colours ``float``
      or ``double``);
    * float64 -> ``double``, float32 -> ``float``, int8 .. uint32 ->
      ``char`` .. ``uint``; int64 and uint64 -> ``int`` / ``uint`` (PLY has
      no 64-bit integers: they read back as int32 / uint32, and a value out
      of that range raises); bool -> ``uchar`` (reads back as uint8).

    Edge and halfedge attributes are not written (PLY has no place for them).

    Parameters
    ----------
    path : str or os.PathLike
        The file to write (overwritten).
    mesh : SurfaceMesh
        The mesh; ``mesh.positions`` (V, 3), ``mesh.fv_indices()`` (F, kmax)
        without the -1 padding, ``mesh.vertex_data`` and ``mesh.face_data``
        are written. The mesh is not changed.
    binary : bool, optional
        ``True`` (default) writes ``binary_little_endian``, ``False`` writes
        ``ascii``.

    Raises
    ------
    MeshFileError
        The file cannot be written, or an attribute cannot be stored so that
        it reads back as itself (the message names it): a dtype PLY has no
        type for (complex, strings, float16, 64-bit integers out of the int32
        range), more than two dimensions, a name with spaces, a column name
        taken by the mesh (``x``, ``vertex_indices``, ...) or by another
        attribute, or a scalar named like a vector column (``u_0``, ``nx``).

    Examples
    --------
    >>> import halfedge as he
    >>> mesh = he.shapes.icosphere(1)
    >>> mesh.vertex_data["normal"] = he.operators.vertex_normals(mesh)   # nx ny nz
    >>> mesh.face_data["label"] = np.arange(mesh.n_faces, dtype=np.int32)
    >>> he.write_ply("sphere.ply", mesh, binary=False)                   # doctest: +SKIP
    """
    name = _name(path)
    positions, flat, sizes = _faces_of(mesh)
    vertex_columns = _ply_write_columns(name, "vertex", getattr(mesh, "vertex_data", {}), positions.shape[0])
    face_columns = _ply_write_columns(name, "face", getattr(mesh, "face_data", {}), sizes.size)
    wide = bool(sizes.size) and int(sizes.max()) > 255
    count_type = "int" if wide else "uchar"
    header = (
        "ply\n"
        f"format {'binary_little_endian' if binary else 'ascii'} 1.0\n"
        "comment written by pyhalfedge\n"
        f"element vertex {positions.shape[0]}\n"
        "property double x\nproperty double y\nproperty double z\n"
        + _ply_property_lines(vertex_columns)
        + f"element face {sizes.size}\n"
        f"property list {count_type} int vertex_indices\n"
        + _ply_property_lines(face_columns)
        + "end_header\n"
    ).encode("ascii")
    if binary:
        payload = _write_ply_binary(header, positions, vertex_columns, flat, sizes, face_columns, wide)
    else:
        payload = _write_ply_ascii(header, positions, vertex_columns, flat, sizes, face_columns)
    _write_bytes(path, payload)


# --------------------------------------------------------------- dispatch
_READERS = {".obj": read_obj_arrays, ".off": read_off_arrays, ".ply": read_ply_arrays}
_WRITERS = {".obj": write_obj, ".off": write_off, ".ply": write_ply}
_MESH_READERS = {".obj": read_obj, ".off": read_off, ".ply": read_ply}


def _suffix(path) -> str:
    suffix = Path(_name(path)).suffix.lower()
    if suffix not in _READERS:
        shown = f"'{suffix}'" if suffix else "none"
        raise MeshFileError(
            f"{_name(path)}: unknown mesh file suffix {shown} "
            f"(supported: {', '.join(SUPPORTED_SUFFIXES)})"
        )
    return suffix


def read_mesh_arrays(path) -> MeshArrays:
    """Read an OBJ, OFF or PLY file into raw arrays, by its suffix (any case).

    Parameters
    ----------
    path : str or os.PathLike
        A file ending in ``.obj``, ``.off`` or ``.ply``.

    Returns
    -------
    vertices : (V, 3) numpy.ndarray of float64
        Vertex positions in file order.
    faces : (F, k) numpy.ndarray of int64, or list of F numpy.ndarray of int64
        0-based vertex indices of each face.

    Raises
    ------
    MeshFileError
        Unknown suffix (the message lists the supported ones), or any error
        of :func:`read_obj_arrays`, :func:`read_off_arrays`,
        :func:`read_ply_arrays`.
    """
    return _READERS[_suffix(path)](path)


def read_mesh(path, repair: bool = False):
    """Read an OBJ, OFF or PLY file into a :class:`~halfedge.SurfaceMesh`, by its suffix.

    The suffix is matched case-insensitively (``.obj``, ``.off``, ``.ply``).
    A PLY file's extra vertex and face properties go into ``mesh.vertex_data``
    and ``mesh.face_data`` (see :func:`read_ply`); OBJ and OFF carry none.

    Parameters
    ----------
    path : str or os.PathLike
        The file to read.
    repair : bool, default False
        False: a file whose faces do not form a manifold mesh raises (as
        below). True: the faces go through :func:`halfedge.repair`
        (exact duplicate vertices merged, repeated and degenerate faces
        removed, non-manifold edges and vertices split, orientation made
        consistent), PLY properties follow the report's maps, and if
        anything changed a :class:`UserWarning` gives the report's summary.

    Returns
    -------
    SurfaceMesh
        The mesh, with vertices and faces in file order (after repair: the
        order of :func:`halfedge.repair`).

    Raises
    ------
    MeshFileError
        Unknown suffix (the message lists the supported ones), or the file
        cannot be read or parsed.
    MeshError
        The faces do not form a manifold mesh (with ``repair=False``); the
        message starts with the file name.

    Examples
    --------
    >>> import halfedge as he
    >>> mesh = he.read_mesh("spot.obj")          # doctest: +SKIP
    >>> mesh.n_vertices, mesh.n_faces            # doctest: +SKIP
    (2930, 5856)
    >>> mesh = he.read_mesh("scan.ply", repair=True)   # doctest: +SKIP
    UserWarning: scan.ply: repair: 812 merged vertices, 3 non manifold edges, ...
    """
    suffix = _suffix(path)
    if not repair:
        return _MESH_READERS[suffix](path)
    mesh, report = read_repaired(path)
    if report:
        warnings.warn(f"{_name(path)}: {report.summary()} (halfedge.repair lists every change)", UserWarning,
                      stacklevel=2)
    return mesh


def read_repaired(path, merge_tolerance: float = 0.0, remove_unused: bool = False):
    """Read a mesh file through :func:`halfedge.repair`: the mesh and the report of what changed.

    What ``read_mesh(path, repair=True)`` does, without the warning: the
    file's vertices and faces (OBJ, OFF, PLY, by suffix) go through
    :func:`halfedge.repair`, and a PLY file's vertex and face properties
    follow ``report.vertex_map`` and ``report.face_map``.

    Parameters
    ----------
    path : str or os.PathLike
        The file to read.
    merge_tolerance, remove_unused
        Passed to :func:`halfedge.repair`.

    Returns
    -------
    mesh : SurfaceMesh
    report : halfedge.RepairReport

    Raises
    ------
    MeshFileError
        The file cannot be read or parsed.
    MeshError
        What :func:`halfedge.repair` raises (out-of-range indices), the
        message starting with the file name.

    Examples
    --------
    >>> from halfedge.io import read_repaired
    >>> mesh, report = read_repaired("scan.obj")      # doctest: +SKIP
    >>> print(report)                                 # doctest: +SKIP
    repair: 2 split vertices
      vertex 9 split into 9, 1204 (2 fans)
      ...
    """
    from .repair import repair

    suffix = _suffix(path)
    if suffix == ".ply":
        name, vertices, faces, vertex_attributes, face_attributes = _read_ply(path, properties=True)
    else:
        name = _name(path)
        vertices, faces = _READERS[suffix](path)
        vertex_attributes, face_attributes = {}, {}
    try:
        mesh, report = repair(vertices, faces, merge_tolerance, remove_unused=remove_unused)
    except MeshError as error:
        raise type(error)(f"{name}: {error}") from error
    for attribute, values in vertex_attributes.items():
        mesh.vertex_data[attribute] = np.asarray(values)[report.vertex_map]
    for attribute, values in face_attributes.items():
        mesh.face_data[attribute] = np.asarray(values)[report.face_map]
    return mesh, report


def write_mesh(path, mesh, **options) -> None:
    """Write a mesh as OBJ, OFF or PLY, by the suffix of ``path`` (any case).

    Parameters
    ----------
    path : str or os.PathLike
        A file ending in ``.obj``, ``.off`` or ``.ply`` (overwritten).
    mesh : SurfaceMesh
        The mesh to write. PLY also writes ``mesh.vertex_data`` and
        ``mesh.face_data`` (see :func:`write_ply`); OBJ and OFF write
        positions and faces only.
    **options
        Passed to the writer; ``binary=False`` selects ASCII PLY.

    Raises
    ------
    MeshFileError
        Unknown suffix (the message lists the supported ones) or the file
        cannot be written.
    """
    _WRITERS[_suffix(path)](path, mesh, **options)
