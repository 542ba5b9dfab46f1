"""Mesh file reading and writing: OBJ, OFF and PLY (halfedge/io.py).

Small files are written to ``tmp_path``; every OBJ syntax feature the reader
accepts has a test, and every error asserts the file name and line number in
its message. The vectorized fast path is checked against the line-by-line
reference parser (the specification) on every accepted OBJ sample.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import halfedge as he
from conftest import require_data, require_package
from halfedge import MeshFileError, SurfaceMesh, shapes
from halfedge import io as hio


def real_mesh(name: str) -> Path:
    """Path of a mesh in ../shared/data (skips, or fails under CI, when it is absent)."""
    return require_data(name)


def write(tmp_path: Path, name: str, content) -> Path:
    path = tmp_path / name
    path.write_bytes(content.encode() if isinstance(content, str) else content)
    return path


def faces_as_lists(faces):
    return [list(map(int, f)) for f in faces]


def reference_obj(path: Path):
    """The line-by-line parser the fast path must agree with."""
    return hio._obj_reference(str(path), hio._normalize_newlines(path.read_bytes()))


def assert_same_arrays(a, b):
    (va, fa), (vb, fb) = a, b
    np.testing.assert_array_equal(va, vb)
    assert faces_as_lists(fa) == faces_as_lists(fb)


SQUARE = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"


# ------------------------------------------------------------------ OBJ syntax
OBJ_SAMPLES = {
    "plain": (SQUARE + "f 1 2 3\nf 1 3 4\n", [[0, 1, 2], [0, 2, 3]]),
    "slash_t": (SQUARE + "vt 0 0\nvt 1 0\nvt 1 1\nf 1/1 2/2 3/3\nf 1/1 3/3 4/2\n", [[0, 1, 2], [0, 2, 3]]),
    "slash_n": (SQUARE + "vn 0 0 1\nf 1//1 2//1 3//1\nf 1//1 3//1 4//1\n", [[0, 1, 2], [0, 2, 3]]),
    "slash_tn": (SQUARE + "vt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3/1/1\nf 1/1/1 3/1/1 4/1/1\n",
                 [[0, 1, 2], [0, 2, 3]]),
    "slash_mixed": (SQUARE + "f 1 2/1 3//1\nf 1/1/1 3 4\n", [[0, 1, 2], [0, 2, 3]]),
    "negative": (SQUARE + "f -4 -3 -2\nf -4 -2 -1\n", [[0, 1, 2], [0, 2, 3]]),
    "negative_relative_to_line": (
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nf -3 -2 -1\nv 0 1 0\nf 1 -2 -1\n", [[0, 1, 2], [0, 2, 3]]),
    "negative_with_slashes": (SQUARE + "vt 0 0\nf -4/-1 -3/-1 -2/-1\nf -4//1 -2//1 -1//1\n",
                              [[0, 1, 2], [0, 2, 3]]),
    "quad": (SQUARE + "f 1 2 3 4\n", [[0, 1, 2, 3]]),
    "mixed_polygons": (SQUARE + "v 2 0 0\nv 2 1 0\nf 1 2 3 4\nf 2 5 6\nf 2 6 3\n",
                       [[0, 1, 2, 3], [1, 4, 5], [1, 5, 2]]),
    "comments": ("# header\n" + SQUARE.replace("v 1 1 0\n", "v 1 1 0 # trailing\n")
                 + "#f 9 9 9\nf 1 2 3 # face comment\nf 1 3 4#tight\n", [[0, 1, 2], [0, 2, 3]]),
    "crlf": ((SQUARE + "f 1 2 3\nf 1 3 4\n").replace("\n", "\r\n"), [[0, 1, 2], [0, 2, 3]]),
    "lone_cr": ((SQUARE + "f 1 2 3\nf 1 3 4\n").replace("\n", "\r"), [[0, 1, 2], [0, 2, 3]]),
    "blank_lines_and_whitespace": ("\n\n  v 0 0 0\n\tv 1 0 0\nv\t1   1  0\n\n   \nv 0 1 0   \n\n"
                                   "  f 1 2 3\nf\t1  3\t4  \n\n", [[0, 1, 2], [0, 2, 3]]),
    "no_final_newline": (SQUARE + "f 1 2 3\nf 1 3 4", [[0, 1, 2], [0, 2, 3]]),
    "ignored_statements": (
        "mtllib x.mtl\no thing\ng group\ns 1\nusemtl red\n" + SQUARE
        + "vt 0 0\nvn 0 0 1\nvp 0.5\nl 1 2\np 3\ncstype bezier\ns off\n"
        + "f 1 2 3\ng other\nusemtl blue\nf 1 3 4\n", [[0, 1, 2], [0, 2, 3]]),
    "keyword_prefixes_are_not_keywords": (SQUARE + "vx 1 2\nfo 1 2 3\nf 1 2 3\n", [[0, 1, 2]]),
    "continuation": ("v 0 0 0\nv 1 0 \\\n 0\nv 1 1 0\nv 0 1 0\nf 1 2 \\\n3\nf 1 3 4\n",
                     [[0, 1, 2], [0, 2, 3]]),
    "backslash_in_comment_does_not_continue": (
        "# C:\\models\\\n" + SQUARE + "f 1 2 3\nf 1 3 4\n", [[0, 1, 2], [0, 2, 3]]),
    "forward_reference": ("f 1 2 3\n" + SQUARE + "f 1 3 4\n", [[0, 1, 2], [0, 2, 3]]),
}


@pytest.mark.parametrize("sample", sorted(OBJ_SAMPLES))
def test_obj_syntax(tmp_path, sample):
    text, faces = OBJ_SAMPLES[sample]
    path = write(tmp_path, "sample.obj", text)
    vertices, read_faces = he.io.read_obj_arrays(path)
    assert vertices.dtype == np.float64 and vertices.shape == (4 + (sample == "mixed_polygons") * 2, 3)
    np.testing.assert_array_equal(vertices[:4], [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    assert faces_as_lists(read_faces) == faces
    assert_same_arrays((vertices, read_faces), reference_obj(path))


@pytest.mark.parametrize("sample", sorted(set(OBJ_SAMPLES) - {"continuation"}))
def test_obj_fast_path_takes_sample_and_agrees_with_reference(sample):
    # the vectorized path must not give up on ordinary syntax (it would be slow)
    data = hio._normalize_newlines(OBJ_SAMPLES[sample][0].encode())
    assert_same_arrays(hio._obj_fast(data), hio._obj_reference("s.obj", data))


def test_obj_uniform_faces_are_one_int64_array(tmp_path):
    _, faces = he.io.read_obj_arrays(write(tmp_path, "q.obj", SQUARE + "f 1 2 3 4\nf 4 3 2 1\n"))
    assert isinstance(faces, np.ndarray) and faces.dtype == np.int64 and faces.shape == (2, 4)


def test_obj_mixed_faces_are_a_list_of_int64_arrays(tmp_path):
    text, _ = OBJ_SAMPLES["mixed_polygons"]
    _, faces = he.io.read_obj_arrays(write(tmp_path, "m.obj", text))
    assert isinstance(faces, list) and [len(f) for f in faces] == [4, 3, 3]
    assert all(isinstance(f, np.ndarray) and f.dtype == np.int64 for f in faces)


@pytest.mark.parametrize("extra", [" 0.5", " 1 0.2 0.3", ""])
def test_obj_w_and_colour_components_are_ignored(tmp_path, extra):
    text = "v 0 0 0{e}\nv 1 0 0{e}\nv 0 1 0\nf 1 2 3\n".format(e=extra)
    vertices, _ = he.io.read_obj_arrays(write(tmp_path, "w.obj", text))
    np.testing.assert_array_equal(vertices, [[0, 0, 0], [1, 0, 0], [0, 1, 0]])  # no division by w


def test_obj_vertex_order_is_kept_and_floats_are_exact(tmp_path):
    rng = np.random.default_rng(1)
    points = rng.normal(size=(50, 3)) * 10.0 ** rng.integers(-30, 30, size=(50, 1))
    text = "".join("v %r %r %r\n" % tuple(p) for p in points.tolist()) + "f 1 2 3\n"
    vertices, _ = he.io.read_obj_arrays(write(tmp_path, "p.obj", text))
    np.testing.assert_array_equal(vertices, points)


def test_obj_many_blocks_of_interleaved_lines(tmp_path):
    # more than 64 runs of v lines exercises the masked (not sliced) selection
    lines, faces = [], []
    for i in range(100):
        lines += [f"v {i} 0 0", "vn 0 0 1", f"v {i} 1 0", "vt 0 0", f"v {i} 0 1"]
        lines.append("f -3 -2 -1")
        faces.append([3 * i, 3 * i + 1, 3 * i + 2])
    path = write(tmp_path, "blocks.obj", "\n".join(lines) + "\n")
    vertices, read = he.io.read_obj_arrays(path)
    assert vertices.shape == (300, 3) and faces_as_lists(read) == faces
    assert_same_arrays((vertices, read), reference_obj(path))


def test_read_obj_returns_a_surface_mesh(tmp_path):
    mesh = he.read_obj(write(tmp_path, "s.obj", OBJ_SAMPLES["plain"][0]))
    assert isinstance(mesh, SurfaceMesh)
    assert (mesh.n_vertices, mesh.n_edges, mesh.n_faces, mesh.n_boundary_loops) == (4, 5, 2, 1)


# ------------------------------------------------------------------ OBJ errors
OBJ_ERRORS = {
    "malformed_vertex": ("v 0 0 0\nv 1 0 0\nv 1.0 abc 2\nf 1 2 3\n",
                         "x.obj:3: malformed vertex line 'v 1.0 abc 2'"),
    "two_coordinates": ("v 0 0 0\nv 1 0\nf 1 2 1\n", "x.obj:2: malformed vertex line 'v 1 0'"),
    "five_coordinates": ("v 0 0 0 1 1\nf 1 1 1\n", "x.obj:1: malformed vertex line"),
    "bare_v": (SQUARE + "v\nf 1 2 3\n", "x.obj:5: malformed vertex line 'v'"),
    "nan": (SQUARE + "v nan 0 0\nf 1 2 3\n", "x.obj:5: non-finite vertex coordinate"),
    "inf": (SQUARE.replace("v 1 1 0", "v 1 inf 0") + "f 1 2 3\n", "x.obj:3: non-finite vertex coordinate"),
    "out_of_range": (SQUARE + "f 1 2 3\nf 1 3 9999\n",
                     "x.obj:6: face index 9999 out of range (file has 4 vertices)"),
    "out_of_range_with_slash": (SQUARE + "f 1 2 3\nf 1/1 5/1 2/1\n",
                                "x.obj:6: face index 5 out of range (file has 4 vertices)"),
    "index_zero": (SQUARE + "f 0 1 2\n", "x.obj:5: face index 0 is invalid (OBJ indices start at 1)"),
    "relative_too_far": ("v 0 0 0\nv 1 0 0\nf -1 -2 -3\nv 0 1 0\n",
                         "x.obj:3: relative face index -3 out of range (2 vertices read so far)"),
    "malformed_face": (SQUARE + "f 1 x 3\n", "x.obj:5: malformed face index 'x' in 'f 1 x 3'"),
    "float_face_index": (SQUARE + "f 1 2.0 3\n", "x.obj:5: malformed face index '2.0'"),
    "empty_vertex_slot": (SQUARE + "f 1 /2 3\n", "x.obj:5: malformed face index '/2'"),
    "two_vertex_face": (SQUARE + "f 1 2 3\nf 1 2\n", "x.obj:6: face with 2 vertices in 'f 1 2'"),
    "no_faces": (SQUARE + "l 1 2\np 3\n", "x.obj: no faces found"),
    "empty": ("", "x.obj: no faces found"),
    "comments_only": ("# nothing here\n\n", "x.obj: no faces found"),
    "crlf_line_numbers": ((SQUARE + "f 1 2 3\nf 1 2 7\n").replace("\n", "\r\n"),
                          "x.obj:6: face index 7 out of range"),
}


@pytest.mark.parametrize("case", sorted(OBJ_ERRORS))
def test_obj_errors_name_file_and_line(tmp_path, case):
    text, message = OBJ_ERRORS[case]
    path = write(tmp_path, "x.obj", text)
    with pytest.raises(MeshFileError) as info:
        he.io.read_obj_arrays(path)
    assert message in str(info.value)
    assert str(info.value).startswith(str(path))


def test_binary_garbage_is_an_error(tmp_path):
    garbage = np.random.default_rng(0).integers(0, 256, size=4096, dtype=np.uint8).tobytes()
    for name in ("garbage.obj", "garbage.off"):
        with pytest.raises(MeshFileError, match="not a text file"):
            he.read_mesh(write(tmp_path, name, garbage))
    with pytest.raises(MeshFileError, match="not a PLY file"):
        he.read_mesh(write(tmp_path, "garbage.ply", garbage))


def test_nul_byte_is_an_error(tmp_path):
    path = write(tmp_path, "nul.obj", (SQUARE + "f 1 2\x003\n").encode())
    with pytest.raises(MeshFileError, match=r"nul\.obj:5: not a text file \(NUL byte"):
        he.read_obj(path)


def test_undecodable_text_is_an_error(tmp_path):
    path = write(tmp_path, "latin.obj", SQUARE.encode() + b"# caf\xe9\nf 1 2 3\n")
    with pytest.raises(MeshFileError, match=r"latin\.obj:5: not a text file \(byte 0xe9"):
        he.read_obj(path)


def test_utf8_comments_are_fine(tmp_path):
    path = write(tmp_path, "utf8.obj", "# café ✓\n" + SQUARE + "f 1 2 3 # é\n")
    assert he.read_obj(path).n_faces == 1


def test_missing_file_names_the_path(tmp_path):
    path = tmp_path / "does_not_exist.obj"
    with pytest.raises(MeshFileError, match="does_not_exist.obj: no such file") as info:
        he.read_mesh(path)
    assert isinstance(info.value.__cause__, FileNotFoundError)


def test_directory_is_an_error(tmp_path):
    folder = tmp_path / "folder.obj"
    folder.mkdir()
    with pytest.raises(MeshFileError, match="folder.obj"):
        he.read_mesh(folder)


def test_mesh_errors_keep_their_class_and_name_the_file(tmp_path):
    text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nf 1 2 3\nf 2 1 4\nf 1 2 5\n"
    path = write(tmp_path, "fin.obj", text)
    with pytest.raises(he.NonManifoldEdgeError, match=r"fin\.obj: edge \(0, 1\) is shared by 3 faces"):
        he.read_obj(path)
    vertices, faces = he.io.read_obj_arrays(path)  # the raw arrays are still readable
    assert faces.shape == (3, 3)


# ------------------------------------------------------------------ dispatch
@pytest.mark.parametrize("suffix", [".stl", ".obj.gz", ""])
def test_unknown_suffix_lists_the_supported_ones(tmp_path, suffix):
    path = write(tmp_path, "mesh" + suffix, OBJ_SAMPLES["plain"][0])
    for call in (lambda: he.read_mesh(path), lambda: he.write_mesh(path, shapes.tetrahedron()),
                 lambda: he.io.read_mesh_arrays(path)):
        with pytest.raises(MeshFileError) as info:
            call()
        assert "unknown mesh file suffix" in str(info.value)
        assert ".obj, .off, .ply" in str(info.value)


@pytest.mark.parametrize("name", ["UPPER.OBJ", "Mixed.Off", "x.PlY"])
def test_suffix_is_case_insensitive(tmp_path, name):
    mesh = shapes.cube()
    he.write_mesh(tmp_path / name, mesh)
    back = he.read_mesh(tmp_path / name)
    np.testing.assert_array_equal(back.positions, mesh.positions)


def test_paths_may_be_strings(tmp_path):
    path = str(tmp_path / "s.off")
    he.write_off(path, shapes.tetrahedron())
    assert he.read_off(path).n_faces == 4


# ------------------------------------------------------------------ OFF
OFF_SAMPLES = {
    "plain": "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n",
    "counts_on_keyword_line": "OFF 4 2 5\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n",
    "no_keyword_two_counts": "4 2\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n",
    "comments_and_blank_lines": ("# made by hand\nOFF # keyword\n\n# counts next\n4 2 0\n0 0 0 # v0\n\n"
                                 "1 0 0\n1 1 0\n0 1 0\n# faces\n3 0 1 2\n\n3 0 2 3 # last\n\n"),
    "coff": ("COFF\n4 2 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n1 1 0 0 0 255 255\n0 1 0 9 9 9 255\n"
             "3 0 1 2 255 0 0\n3 0 2 3 0.5 0.5 0.5\n"),
    "noff": "NOFF\n4 2 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n1 1 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n3 0 2 3\n",
    "cnoff_tabs_crlf": ("CNOFF\r\n4\t2\t0\r\n0 0 0\t0 0 1 1 1 1 1\r\n1 0 0 0 0 1 1 1 1 1\r\n"
                        "1 1 0 0 0 1 1 1 1 1\r\n0 1 0 0 0 1 1 1 1 1\r\n3  0 1 2\r\n 3 0 2 3\r\n"),
    "stoff": "STOFF\n4 2 0\n0 0 0 0 0\n1 0 0 1 0\n1 1 0 1 1\n0 1 0 0 1\n3 0 1 2\n3 0 2 3\n",
    "4off": "4OFF\n4 2 0\n0 0 0 2\n1 0 0 2\n1 1 0 2\n0 1 0 2\n3 0 1 2\n3 0 2 3\n",
    "noff_dimension": "nOFF\n3\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n",
    "faces_with_int_colours": "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2 1 2 3\n3 0 2 3 4 5 6\n",
    "vertex_widths_differ": "OFF\n4 2 0\n0 0 0 7\n1 0 0\n1 1 0 8 9\n0 1 0\n3 0 1 2\n3 0 2 3\n",
}


@pytest.mark.parametrize("sample", sorted(OFF_SAMPLES))
def test_off_syntax(tmp_path, sample):
    vertices, faces = he.io.read_off_arrays(write(tmp_path, "s.off", OFF_SAMPLES[sample]))
    np.testing.assert_array_equal(vertices, [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    assert faces_as_lists(faces) == [[0, 1, 2], [0, 2, 3]]


def off_paths(text: str):
    """(fast path result or None, reference result) for an OFF text."""
    data = hio._COMMENT.sub(b"", hio._normalize_newlines(text.encode()))
    n_vertices, n_faces, coordinates, offset = hio._off_header("s.off", hio._iter_lines(data))
    reference = hio._off_reference("s.off", data.split(b"\n"), offset, n_vertices, n_faces,
                                   coordinates, offset)
    try:
        fast = hio._off_fast(data, offset, n_vertices, n_faces, coordinates)
    except hio._Fallback:
        fast = None
    return fast, reference


@pytest.mark.parametrize("sample", sorted(OFF_SAMPLES))
def test_off_fast_path_agrees_with_reference(sample):
    fast, reference = off_paths(OFF_SAMPLES[sample])
    # float face colours and uneven vertex rows are left to the reference parser
    assert (fast is None) == (sample in {"coff", "vertex_widths_differ"})
    if fast is not None:
        assert_same_arrays(fast, reference)


def test_off_polygons(tmp_path):
    text = "OFF\n6 3 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n2 0 0\n2 1 0\n4 0 1 2 3\n3 1 4 5\n3 1 5 2\n"
    vertices, faces = he.io.read_off_arrays(write(tmp_path, "p.off", text))
    assert faces_as_lists(faces) == [[0, 1, 2, 3], [1, 4, 5], [1, 5, 2]]
    assert he.read_off(tmp_path / "p.off").n_faces == 3


OFF_ERRORS = {
    "bad_counts": ("OFF\n4 two 0\n", "x.off:2: expected the counts"),
    "unknown_variant": ("ZOFF\n3 1 0\n", "x.off:1: unknown OFF variant 'ZOFF'"),
    "binary": ("OFF BINARY\n", "x.off:1: binary OFF files are not supported"),
    "dimension_4": ("nOFF 4\n1 1 0\n", "x.off:1: only 3-dimensional nOFF"),
    "empty": ("# nothing\n", "x.off: empty file"),
    "malformed_vertex": ("OFF\n3 1 0\n0 0 0\n1 x 0\n0 1 0\n3 0 1 2\n",
                         "x.off:4: malformed vertex line '1 x 0'"),
    "short_vertex": ("OFF\n3 1 0\n0 0 0\n1 0\n0 1 0\n3 0 1 2\n", "x.off:4: malformed vertex line '1 0'"),
    "short_4off_vertex": ("4OFF\n3 1 0\n0 0 0 1\n1 0 0\n0 1 0 1\n3 0 1 2\n", "x.off:4: malformed vertex"),
    "out_of_range": ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n\n3 0 1 3\n",
                     "x.off:7: face index 3 out of range (file has 3 vertices)"),
    "negative_index": ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", "x.off:6: face index -1 out of range"),
    "short_face": ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n", "x.off:6: malformed face line '4 0 1 2'"),
    "two_vertex_face": ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n", "x.off:6: face with 2 vertices"),
    "truncated_faces": ("OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
                        "x.off:6: file ends after 1 of 2 faces (announced on line 2)"),
    "truncated_vertices": ("OFF\n3 1 0\n0 0 0\n1 0 0\n", "x.off:4: file ends after 2 of 3 vertices"),
    "extra_data": ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 2\n",
                   "x.off:7: unexpected data after the 1 faces announced on line 2"),
    "no_faces": ("OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n", "x.off:2: the header announces no faces"),
    "nan": ("OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n", "x.off:4: non-finite vertex coordinate"),
}


@pytest.mark.parametrize("case", sorted(OFF_ERRORS))
def test_off_errors_name_file_and_line(tmp_path, case):
    text, message = OFF_ERRORS[case]
    path = write(tmp_path, "x.off", text)
    with pytest.raises(MeshFileError) as info:
        he.io.read_off_arrays(path)
    assert message in str(info.value)


# ------------------------------------------------------------------ PLY
def ply(header_lines, body: bytes, fmt="ascii") -> bytes:
    header = "\n".join(["ply", f"format {fmt} 1.0", *header_lines, "end_header"]) + "\n"
    return header.encode() + body


VERTEX_XYZ = ["element vertex 4", "property float x", "property float y", "property float z"]
FACE_LIST = ["element face 2", "property list uchar int vertex_indices"]
SQUARE_PLY_ASCII = b"0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n"
SQUARE_VERTICES = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=float)


def binary_square(endian="<", count="u1", index="i4", face_extra=None, vertex_extra=False) -> bytes:
    """Body of the 4-vertex 2-triangle square in binary, built field by field with numpy."""
    vertex_fields = [("x", endian + "f4"), ("y", endian + "f4"), ("z", endian + "f4")]
    if vertex_extra:
        vertex_fields = [("nx", endian + "f8")] + vertex_fields + [("red", "u1")]
    vertices = np.zeros(4, dtype=vertex_fields)
    for axis, column in zip("xyz", SQUARE_VERTICES.T):
        vertices[axis] = column
    face_fields = [("n", endian + count), ("i", endian + index, (3,))]
    if face_extra:
        face_fields.append(("extra", endian + face_extra))
    faces = np.zeros(2, dtype=face_fields)
    faces["n"] = 3
    faces["i"] = [[0, 1, 2], [0, 2, 3]]
    return vertices.tobytes() + faces.tobytes()


PLY_SAMPLES = {
    "ascii": ply(VERTEX_XYZ + FACE_LIST, SQUARE_PLY_ASCII),
    "ascii_comments_obj_info_crlf": ply(
        ["comment hello", "obj_info x"] + VERTEX_XYZ + FACE_LIST, SQUARE_PLY_ASCII
    ).replace(b"\n", b"\r\n"),
    "ascii_vertex_index_and_int_count": ply(
        VERTEX_XYZ + ["element face 2", "property list int uint vertex_index"], SQUARE_PLY_ASCII),
    "ascii_extra_vertex_properties": ply(
        ["element vertex 4", "property double nx", "property float x", "property float y",
         "property float z", "property uchar red"] + FACE_LIST,
        b"9 0 0 0 1\n9 1 0 0 2\n9 1 1 0 3\n9 0 1 0 4\n3 0 1 2\n3 0 2 3\n"),
    "ascii_yxz_order": ply(
        ["element vertex 4", "property float y", "property float x", "property float z"] + FACE_LIST,
        b"0 0 0\n0 1 0\n1 1 0\n1 0 0\n3 0 1 2\n3 0 2 3\n"),
    "ascii_other_elements_skipped": ply(
        ["element material 1", "property list uchar float ambient", "property uchar id"] + VERTEX_XYZ
        + ["element edge 2", "property int vertex1", "property int vertex2"] + FACE_LIST
        + ["element tail 1", "property list uchar int stuff"],
        b"3 0.1 0.2 0.3 7\n" + SQUARE_PLY_ASCII.replace(b"3 0 1 2", b"0 1\n2 3\n3 0 1 2") + b"2 5 6\n"),
    "ascii_face_extra_property": ply(
        VERTEX_XYZ + ["element face 2", "property uchar flags", "property list uchar int vertex_indices",
                      "property float quality"],
        b"0 0 0\n1 0 0\n1 1 0\n0 1 0\n1 3 0 1 2 0.5\n2 3 0 2 3 0.25\n"),
    "ascii_blank_lines": ply(VERTEX_XYZ + FACE_LIST, b"\n" + SQUARE_PLY_ASCII.replace(b"\n", b"\n\n")),
    "binary_le": ply(VERTEX_XYZ + FACE_LIST, binary_square(), "binary_little_endian"),
    "binary_be": ply(VERTEX_XYZ + FACE_LIST, binary_square(">"), "binary_big_endian"),
    "binary_int_count_uint_index": ply(
        VERTEX_XYZ + ["element face 2", "property list int uint vertex_index"],
        binary_square(count="i4", index="u4"), "binary_little_endian"),
    "binary_extra_properties": ply(
        ["element vertex 4", "property double nx", "property float x", "property float y",
         "property float z", "property uchar red", "element face 2",
         "property list uchar int vertex_indices", "property short extra"],
        binary_square(face_extra="i2", vertex_extra=True), "binary_little_endian"),
    "binary_other_elements_skipped": ply(
        ["element material 2", "property list uchar float ambient", "property uchar id"] + VERTEX_XYZ
        + ["element edge 1", "property int vertex1", "property int vertex2"] + FACE_LIST
        + ["element tail 2", "property list uchar int stuff"],
        (np.array([2], "u1").tobytes() + np.array([0.1, 0.2], "<f4").tobytes() + b"\x07"
         + np.array([3], "u1").tobytes() + np.array([0.1, 0.2, 0.3], "<f4").tobytes() + b"\x08")
        + binary_square()[:48] + np.array([0, 1], "<i4").tobytes() + binary_square()[48:]
        + b"\x01" + np.array([5], "<i4").tobytes() + b"\x00", "binary_little_endian"),
}


@pytest.mark.parametrize("sample", sorted(PLY_SAMPLES))
def test_ply_syntax(tmp_path, sample):
    vertices, faces = he.io.read_ply_arrays(write(tmp_path, "s.ply", PLY_SAMPLES[sample]))
    assert vertices.dtype == np.float64
    np.testing.assert_array_equal(vertices, SQUARE_VERTICES)
    assert faces_as_lists(faces) == [[0, 1, 2], [0, 2, 3]]


@pytest.mark.parametrize("binary", [False, True])
def test_ply_mixed_polygons(tmp_path, binary):
    header = ["element vertex 6", "property double x", "property double y", "property double z",
              "element face 3", "property list uchar int vertex_indices"]
    positions = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0], [2, 1, 0]], float)
    faces = [[0, 1, 2, 3], [1, 4, 5], [1, 5, 2]]
    if binary:
        body = positions.astype("<f8").tobytes() + b"".join(
            bytes([len(f)]) + np.array(f, "<i4").tobytes() for f in faces)
        content = ply(header, body, "binary_little_endian")
    else:
        body = "".join("%r %r %r\n" % tuple(p) for p in positions.tolist())
        body += "".join(f"{len(f)} " + " ".join(map(str, f)) + "\n" for f in faces)
        content = ply(header, body.encode())
    vertices, read = he.io.read_ply_arrays(write(tmp_path, "m.ply", content))
    np.testing.assert_array_equal(vertices, positions)
    assert faces_as_lists(read) == faces


def test_ply_float32_is_widened_exactly(tmp_path):
    values = np.array([[0.1, 0.2, 0.3], [1e-30, -2.5, 3e30], [0.0, 1.0, 7.0]], dtype=np.float32)
    face = np.zeros(1, dtype=[("n", "u1"), ("i", "<i4", (3,))])
    face["n"], face["i"] = 3, [0, 1, 2]
    header = ["element vertex 3", "property float x", "property float y", "property float z",
              "element face 1", "property list uchar int vertex_indices"]
    path = write(tmp_path, "f.ply", ply(header, values.astype("<f4").tobytes() + face.tobytes(),
                                        "binary_little_endian"))
    vertices, _ = he.io.read_ply_arrays(path)
    np.testing.assert_array_equal(vertices, values.astype(np.float64))


PLY_ERRORS = {
    "not_ply": (b"plx\n", "x.ply:1: not a PLY file"),
    "no_end_header": (b"ply\nformat ascii 1.0\nelement vertex 0\n", "x.ply: PLY header has no 'end_header'"),
    "no_format": (b"ply\nelement vertex 0\nend_header\n", "x.ply: PLY header has no 'format' line"),
    "bad_format": (b"ply\nformat utf16 1.0\nend_header\n",
                   "x.ply:2: malformed PLY header line 'format utf16 1.0'"),
    "bad_type": (ply(["element vertex 1", "property quad x"], b""), "x.ply:4: malformed PLY header line"),
    "no_vertex": (ply(FACE_LIST, b""), "x.ply: PLY header has no 'vertex' element"),
    "no_xyz": (ply(["element vertex 1", "property float x", "property float y"] + FACE_LIST, b""),
               "x.ply:3: PLY vertex element lacks one of the properties x, y, z"),
    "no_face": (ply(VERTEX_XYZ, b"0 0 0\n" * 4), "x.ply: no faces"),
    "no_index_list": (ply(VERTEX_XYZ + ["element face 1", "property list uchar int corners"], b""),
                      "x.ply:7: PLY face element has no list property"),
    "ascii_malformed_row": (ply(VERTEX_XYZ + FACE_LIST, SQUARE_PLY_ASCII.replace(b"1 1 0", b"1 one 0")),
                            "x.ply:12: malformed 'vertex' row '1 one 0'"),
    "ascii_short_face": (ply(VERTEX_XYZ + FACE_LIST, SQUARE_PLY_ASCII.replace(b"3 0 2 3", b"3 0 2")),
                         "x.ply:15: malformed 'face' row '3 0 2'"),
    "ascii_out_of_range": (ply(VERTEX_XYZ + FACE_LIST, SQUARE_PLY_ASCII.replace(b"3 0 2 3", b"3 0 2 4")),
                           "x.ply:15: face index 4 out of range (file has 4 vertices)"),
    "ascii_two_vertex_face": (ply(VERTEX_XYZ + FACE_LIST, SQUARE_PLY_ASCII.replace(b"3 0 1 2", b"2 0 1")),
                              "x.ply:14: face with 2 vertices"),
    "ascii_truncated": (ply(VERTEX_XYZ + FACE_LIST, SQUARE_PLY_ASCII[:-8]),
                        "x.ply:14: file ends in element 'face' after 1 of 2 rows"),
    "ascii_extra": (ply(VERTEX_XYZ + FACE_LIST, SQUARE_PLY_ASCII + b"3 0 1 2\n"),
                    "x.ply:16: unexpected data after the last PLY element"),
    "binary_truncated_vertices": (ply(VERTEX_XYZ + FACE_LIST, binary_square()[:40], "binary_little_endian"),
                                  "x.ply: file is truncated inside element 'vertex'"),
    "binary_truncated_faces": (ply(VERTEX_XYZ + FACE_LIST, binary_square()[:-3], "binary_little_endian"),
                               "x.ply: file is truncated inside element 'face' (row 1 of 2)"),
    "binary_trailing_data": (ply(VERTEX_XYZ + FACE_LIST, binary_square() + b"junk", "binary_little_endian"),
                             "x.ply: 4 bytes of unexpected data after the last PLY element"),
    "binary_out_of_range": (ply(VERTEX_XYZ + FACE_LIST, binary_square()[:-4] + np.array([9], "<i4").tobytes(),
                                "binary_little_endian"),
                            "x.ply: face 1: face index 9 out of range (file has 4 vertices)"),
    "binary_nan": (ply(VERTEX_XYZ + FACE_LIST, np.array([np.nan], "<f4").tobytes() + binary_square()[4:],
                       "binary_little_endian"), "x.ply: vertex 0 has a non-finite coordinate"),
}


@pytest.mark.parametrize("case", sorted(PLY_ERRORS))
def test_ply_errors_name_file_and_line(tmp_path, case):
    content, message = PLY_ERRORS[case]
    path = write(tmp_path, "x.ply", content)
    with pytest.raises(MeshFileError) as info:
        he.io.read_ply_arrays(path)
    assert message in str(info.value)


# ------------------------------------------------------------------ round trips
def mixed_polygon_mesh() -> SurfaceMesh:
    """A cube whose top face is split into two triangles: 5 quads and 2 triangles."""
    cube = shapes.cube()
    faces = [list(f) for f in cube.fv_indices()]
    top = faces.pop(1)
    faces[1:1] = [[top[0], top[1], top[2]], [top[0], top[2], top[3]]]
    return SurfaceMesh(cube.positions, faces)


def awkward_float_mesh() -> SurfaceMesh:
    """An icosphere with coordinates that need all 17 digits, tiny, huge and negative zero."""
    sphere = shapes.icosphere(2)
    rng = np.random.default_rng(7)
    positions = sphere.positions * (1 + rng.random(sphere.positions.shape) * 1e-9)
    positions[0] = [1e-300, -0.0, 1.0000000000000002]
    positions[1] = [1e300, 5e-324, -123456789.12345679]
    return SurfaceMesh(positions, sphere.fv_indices())


ROUND_TRIP_MESHES = {
    "triangles": awkward_float_mesh,
    "quads": shapes.cube,
    "mixed_polygons": mixed_polygon_mesh,
    "grid_with_boundary": lambda: shapes.grid(7, 5),
}
FORMATS = {
    "obj": ("m.obj", {}),
    "off": ("m.off", {}),
    "ply_ascii": ("m.ply", {"binary": False}),
    "ply_binary": ("m.ply", {}),
}


@pytest.mark.parametrize("fmt", sorted(FORMATS))
@pytest.mark.parametrize("kind", sorted(ROUND_TRIP_MESHES))
def test_round_trip_is_exact(tmp_path, fmt, kind):
    mesh = ROUND_TRIP_MESHES[kind]()
    name, options = FORMATS[fmt]
    he.write_mesh(tmp_path / name, mesh, **options)
    back = he.read_mesh(tmp_path / name)
    np.testing.assert_array_equal(back.positions, mesh.positions)
    assert np.signbit(back.positions).tolist() == np.signbit(mesh.positions).tolist()  # -0.0 survives
    np.testing.assert_array_equal(back.fv_indices(), mesh.fv_indices())
    assert (back.n_edges, back.n_boundary_loops) == (mesh.n_edges, mesh.n_boundary_loops)


def test_ply_writer_encodings(tmp_path):
    mesh = shapes.tetrahedron()
    he.write_ply(tmp_path / "b.ply", mesh)
    he.write_ply(tmp_path / "a.ply", mesh, binary=False)
    assert b"format binary_little_endian 1.0\n" in (tmp_path / "b.ply").read_bytes()
    assert b"format ascii 1.0\n" in (tmp_path / "a.ply").read_bytes()
    assert b"property double x\n" in (tmp_path / "a.ply").read_bytes()


def test_writers_report_unwritable_paths(tmp_path):
    target = tmp_path / "missing_folder" / "m.obj"
    with pytest.raises(MeshFileError, match="missing_folder"):
        he.write_obj(target, shapes.tetrahedron())


def test_writers_drop_the_padding(tmp_path):
    he.write_obj(tmp_path / "m.obj", mixed_polygon_mesh())
    face_lines = [l for l in (tmp_path / "m.obj").read_text().splitlines() if l.startswith("f ")]
    assert [len(l.split()) - 1 for l in face_lines] == [4, 3, 3, 4, 4, 4, 4]
    assert all("0" not in l.split()[1:] and "-1" not in l for l in face_lines)


# ------------------------------------------------------------------ real meshes
REAL = {"spot.obj": (2930, 5856, 0), "bunnyhead.obj": (1550, 3000, 1)}


@pytest.mark.parametrize("name", sorted(REAL))
def test_real_mesh_counts(name):
    path = real_mesh(name)
    n_vertices, n_faces, n_loops = REAL[name]
    vertices, faces = he.io.read_obj_arrays(path)
    assert vertices.shape == (n_vertices, 3) and faces.shape == (n_faces, 3)
    mesh = he.read_mesh(path)
    assert (mesh.n_vertices, mesh.n_faces, mesh.n_boundary_loops) == (n_vertices, n_faces, n_loops)
    assert_same_arrays((vertices, faces), reference_obj(path))


def test_real_mesh_first_lines(tmp_path):
    path = real_mesh("spot.obj")
    vertices, faces = he.io.read_obj_arrays(path)
    np.testing.assert_array_equal(vertices[0], [0.348799, -0.334989, -0.0832331])
    assert faces[0].tolist() == [738, 734, 735]  # "f 739/1 735/2 736/3", 1-based


@pytest.mark.parametrize("name", sorted(REAL))
@pytest.mark.parametrize("fmt", sorted(FORMATS))
def test_real_mesh_round_trip(tmp_path, name, fmt):
    mesh = he.read_mesh(real_mesh(name))
    file_name, options = FORMATS[fmt]
    he.write_mesh(tmp_path / file_name, mesh, **options)
    back = he.read_mesh(tmp_path / file_name)
    np.testing.assert_array_equal(back.positions, mesh.positions)
    np.testing.assert_array_equal(back.fv_indices(), mesh.fv_indices())


@pytest.mark.parametrize("name", sorted(REAL))
def test_real_mesh_equals_openmesh_reader(name):
    om = require_package("openmesh", "openmesh", reason="openmesh is needed for the reader cross-check")
    path = real_mesh(name)
    theirs = om.read_trimesh(str(path))
    vertices, faces = he.io.read_obj_arrays(path)
    np.testing.assert_array_equal(theirs.face_vertex_indices(), faces)
    # openmesh's points() are float64, but its OBJ reader parses coordinates
    # as float32 (OpenMesh::Vec3f) before storing them: ours, rounded to
    # float32, equal them exactly; unrounded they differ by up to ~6e-8.
    points = theirs.points()
    assert points.dtype == np.float64
    np.testing.assert_array_equal(points, vertices.astype(np.float32).astype(np.float64))
    np.testing.assert_allclose(points, vertices, rtol=0, atol=1e-6)


def test_openmesh_reads_what_we_write(tmp_path):
    om = require_package("openmesh", "openmesh", reason="openmesh is needed for the writer cross-check")
    mesh = shapes.icosphere(2)
    for name, options in (("m.obj", {}), ("m.off", {}), ("m.ply", {}), ("a.ply", {"binary": False})):
        he.write_mesh(tmp_path / name, mesh, **options)
        theirs = om.read_trimesh(str(tmp_path / name))
        np.testing.assert_array_equal(theirs.face_vertex_indices(), mesh.fv_indices())
        np.testing.assert_allclose(theirs.points(), mesh.positions, rtol=0, atol=1e-6)


# ------------------------------------------------------------------ PLY attributes (vertex_data, face_data)
def with_attributes(mesh: SurfaceMesh) -> SurfaceMesh:
    """``mesh`` with vertex and face attributes of every kind the PLY writer stores."""
    rng = np.random.default_rng(3)
    nv, nf = mesh.n_vertices, mesh.n_faces
    vd, fd = mesh.vertex_data, mesh.face_data
    vd["u"] = rng.standard_normal(nv)                                   # double
    vd["u"][:3] = [np.inf, np.nan, -0.0]                                # distances may be inf
    vd["w32"] = rng.standard_normal(nv).astype(np.float32)              # float
    vd["w32"][0] = np.float32(1e-45)                                    # a float32 subnormal
    vd["normal"] = rng.standard_normal((nv, 3))                         # nx ny nz
    vd["color"] = rng.integers(0, 256, (nv, 4)).astype(np.uint8)        # red green blue alpha
    vd["grad"] = rng.standard_normal((nv, 2)).astype(np.float32)        # grad_0 grad_1
    vd["degree"] = rng.integers(-2**31, 2**31, nv).astype(np.int32)     # int
    vd["small"] = rng.integers(-128, 128, nv).astype(np.int8)           # char
    fd["label"] = rng.integers(0, 2**16, nf).astype(np.uint16)          # ushort
    fd["X"] = rng.standard_normal((nf, 3))                              # X_0 X_1 X_2
    fd["big"] = rng.integers(0, 2**32, nf).astype(np.uint32)            # uint
    fd["area"] = rng.random(nf).astype(np.float32)
    return mesh


def assert_same_attributes(back: SurfaceMesh, mesh: SurfaceMesh) -> None:
    for ours, theirs in ((back.vertex_data, mesh.vertex_data), (back.face_data, mesh.face_data)):
        assert list(ours) == list(theirs)
        for key in theirs:
            assert ours[key].dtype == theirs[key].dtype, key
            np.testing.assert_array_equal(ours[key], theirs[key])   # NaN where NaN, inf where inf
            assert np.signbit(ours[key]).tolist() == np.signbit(theirs[key]).tolist(), key


ENCODINGS = {"ascii": {"binary": False}, "binary": {"binary": True}}


@pytest.mark.parametrize("encoding", sorted(ENCODINGS))
@pytest.mark.parametrize("kind", sorted(ROUND_TRIP_MESHES))
def test_ply_attributes_round_trip_exactly(tmp_path, encoding, kind):
    mesh = with_attributes(ROUND_TRIP_MESHES[kind]())
    he.write_ply(tmp_path / "a.ply", mesh, **ENCODINGS[encoding])
    back = he.read_ply(tmp_path / "a.ply")
    np.testing.assert_array_equal(back.positions, mesh.positions)
    np.testing.assert_array_equal(back.fv_indices(), mesh.fv_indices())
    assert_same_attributes(back, mesh)


@pytest.mark.parametrize("encoding", sorted(ENCODINGS))
def test_ply_attributes_through_read_mesh_and_write_mesh(tmp_path, encoding):
    mesh = with_attributes(shapes.icosphere(1))
    he.write_mesh(tmp_path / "a.PLY", mesh, **ENCODINGS[encoding])
    assert_same_attributes(he.read_mesh(tmp_path / "a.PLY"), mesh)
    he.write_mesh(tmp_path / "a.obj", mesh)                     # OBJ has no place for them
    back = he.read_mesh(tmp_path / "a.obj")
    assert len(back.vertex_data) == 0 and len(back.face_data) == 0


def test_ply_attribute_names_and_types_in_the_header(tmp_path):
    mesh = with_attributes(shapes.tetrahedron())
    he.write_ply(tmp_path / "a.ply", mesh, binary=False)
    header = (tmp_path / "a.ply").read_text().split("end_header\n")[0].splitlines()
    properties = [line.split(" ", 1)[1] for line in header if line.startswith("property")]
    assert properties == [
        "double x", "double y", "double z", "double u", "float w32",
        "double nx", "double ny", "double nz",
        "uchar red", "uchar green", "uchar blue", "uchar alpha",
        "float grad_0", "float grad_1", "int degree", "char small",
        "list uchar int vertex_indices", "ushort label", "double X_0", "double X_1", "double X_2",
        "uint big", "float area",
    ]


@pytest.mark.parametrize("encoding", sorted(ENCODINGS))
def test_ply_narrowed_types_read_back_as_documented(tmp_path, encoding):
    """PLY has no 64-bit integers and no bool: int64 -> int, uint64 -> uint, bool -> uchar."""
    mesh = shapes.tetrahedron()
    mesh.vertex_data["index"] = np.array([-2**31, 0, 7, 2**31 - 1], dtype=np.int64)
    mesh.vertex_data["count"] = np.array([0, 1, 2, 2**32 - 1], dtype=np.uint64)
    mesh.face_data["flag"] = np.array([True, False, True, True])
    he.write_ply(tmp_path / "a.ply", mesh, **ENCODINGS[encoding])
    back = he.read_ply(tmp_path / "a.ply")
    assert back.vertex_data["index"].dtype == np.int32
    assert back.vertex_data["count"].dtype == np.uint32
    assert back.face_data["flag"].dtype == np.uint8
    np.testing.assert_array_equal(back.vertex_data["index"], mesh.vertex_data["index"])
    np.testing.assert_array_equal(back.vertex_data["count"], mesh.vertex_data["count"])
    np.testing.assert_array_equal(back.face_data["flag"], [1, 0, 1, 1])


def test_write_ply_does_not_change_the_mesh(tmp_path):
    mesh = with_attributes(shapes.icosphere(1))
    mesh.face_data["flag"] = np.ones(mesh.n_faces, dtype=bool)
    mesh.vertex_data["index"] = np.arange(mesh.n_vertices)        # int64, narrowed only in the file
    before = {k: mesh.vertex_data[k].copy() for k in mesh.vertex_data}
    he.write_ply(tmp_path / "a.ply", mesh, binary=False)
    assert mesh.face_data["flag"].dtype == bool and mesh.vertex_data["index"].dtype == np.int64
    for key, values in before.items():
        np.testing.assert_array_equal(mesh.vertex_data[key], values)


def test_ply_float32_ascii_is_exact_for_any_value(tmp_path):
    """float32 attributes survive ASCII exactly: they are written as their exact float64 value."""
    mesh = shapes.icosphere(3)
    rng = np.random.default_rng(11)
    bits = rng.integers(0, 2**32, mesh.n_vertices, dtype=np.uint64).astype(np.uint32)
    values = bits.view(np.float32).copy()
    values[~np.isfinite(values)] = np.float32(3.4028235e38)
    mesh.vertex_data["f"] = values
    he.write_ply(tmp_path / "a.ply", mesh, binary=False)
    back = he.read_ply(tmp_path / "a.ply")
    np.testing.assert_array_equal(back.vertex_data["f"], values)


OPENMESH_LIKE_HEADER = (
    VERTEX_XYZ + ["property float nx", "property float ny", "property float nz", "property uchar red",
                  "property uchar green", "property uchar blue", "property float quality",
                  "element face 2", "property uchar flags", "property list uchar int vertex_indices",
                  "property uchar red", "property uchar green", "property uchar blue", "property double q"]
)
OPENMESH_LIKE_ROWS = [
    [0, 0, 0, 0, 0, 1, 10, 20, 30, 0.5], [1, 0, 0, 0, 0, 1, 11, 21, 31, 1.5],
    [1, 1, 0, 0, 0, 1, 12, 22, 32, 2.5], [0, 1, 0, 0, 0, 1, 13, 23, 33, 3.5],
]


def openmesh_like_file(binary: bool, endian: str = "<") -> bytes:
    """The square with normals, colours and a quality per vertex, flags, colours and q per face."""
    if not binary:
        body = "".join(" ".join(f"{v:g}" for v in row) + "\n" for row in OPENMESH_LIKE_ROWS)
        body += "7 3 0 1 2 200 100 0 0.25\n8 3 0 2 3 201 101 1 -0.125\n"
        return ply(OPENMESH_LIKE_HEADER, body.encode())
    vertex = np.zeros(4, dtype=[(n, endian + t) for n, t in zip(
        ["x", "y", "z", "nx", "ny", "nz", "r", "g", "b", "quality"],
        ["f4"] * 6 + ["u1"] * 3 + ["f4"])])
    for j, n in enumerate(vertex.dtype.names):
        vertex[n] = [row[j] for row in OPENMESH_LIKE_ROWS]
    face = np.zeros(2, dtype=[("flags", "u1"), ("n", "u1"), ("i", endian + "i4", (3,)), ("r", "u1"),
                              ("g", "u1"), ("b", "u1"), ("q", endian + "f8")])
    face["flags"], face["n"], face["i"] = [7, 8], 3, [[0, 1, 2], [0, 2, 3]]
    face["r"], face["g"], face["b"], face["q"] = [200, 201], [100, 101], [0, 1], [0.25, -0.125]
    fmt = "binary_little_endian" if endian == "<" else "binary_big_endian"
    return ply(OPENMESH_LIKE_HEADER, vertex.tobytes() + face.tobytes(), fmt)


@pytest.mark.parametrize("encoding", ["ascii", "binary_le", "binary_be"])
def test_ply_reads_hand_written_properties(tmp_path, encoding):
    content = openmesh_like_file(encoding != "ascii", ">" if encoding == "binary_be" else "<")
    mesh = he.read_ply(write(tmp_path, "h.ply", content))
    vd, fd = mesh.vertex_data, mesh.face_data
    assert list(vd) == ["normal", "color", "quality"] and list(fd) == ["flags", "color", "q"]
    assert (vd["normal"].dtype, vd["color"].dtype, vd["quality"].dtype) == (np.float32, np.uint8, np.float32)
    assert (fd["flags"].dtype, fd["color"].dtype, fd["q"].dtype) == (np.uint8, np.uint8, np.float64)
    assert all(a.dtype.isnative for a in (*vd.values(), *fd.values()))
    np.testing.assert_array_equal(vd["normal"], [[0, 0, 1]] * 4)
    np.testing.assert_array_equal(vd["color"], [[10, 20, 30], [11, 21, 31], [12, 22, 32], [13, 23, 33]])
    np.testing.assert_array_equal(vd["quality"], [0.5, 1.5, 2.5, 3.5])
    np.testing.assert_array_equal(fd["flags"], [7, 8])
    np.testing.assert_array_equal(fd["color"], [[200, 100, 0], [201, 101, 1]])
    np.testing.assert_array_equal(fd["q"], [0.25, -0.125])
    assert faces_as_lists(mesh.fv_indices()) == [[0, 1, 2], [0, 2, 3]]


def test_ply_ascii_fast_path_reads_openmesh_like_files(tmp_path, monkeypatch):
    """Float normals, uchar colours and face scalars take the vectorized path (no line-by-line parse)."""
    def refuse(*args):
        raise AssertionError("the line-by-line parser was used")

    path = write(tmp_path, "h.ply", openmesh_like_file(False))
    expected = he.read_ply(path)
    monkeypatch.setattr(hio, "_ply_ascii_reference", refuse)
    assert_same_attributes(he.read_ply(path), expected)
    mesh = with_attributes(shapes.icosphere(1))
    he.write_ply(tmp_path / "a.ply", mesh, binary=False)
    assert_same_attributes(he.read_ply(tmp_path / "a.ply"), mesh)


@pytest.mark.parametrize("kind", sorted(ROUND_TRIP_MESHES))
def test_ply_ascii_fast_path_agrees_with_reference(tmp_path, monkeypatch, kind):
    mesh = with_attributes(ROUND_TRIP_MESHES[kind]())
    he.write_ply(tmp_path / "a.ply", mesh, binary=False)
    fast = he.read_ply(tmp_path / "a.ply")

    def no_fast_path(*args):
        raise hio._Fallback

    monkeypatch.setattr(hio, "_ply_ascii_fast", no_fast_path)
    reference = he.read_ply(tmp_path / "a.ply")
    assert_same_attributes(reference, fast)
    assert_same_attributes(reference, mesh)


def test_ply_grouping_rules(tmp_path):
    """Only consecutive columns of one type make a vector; anything else stays a scalar."""
    header = ["element vertex 3", "property float x", "property float y", "property float z",
              "property float nx", "property float ny", "property double nz",     # mixed types
              "property int a_0", "property int a_1", "property float a_2",       # run of two
              "property uchar b_1",                                              # no _0: scalar
              "property list uchar float uv",                                    # uniform list
              "element face 1", "property list uchar int vertex_indices"]
    body = b"0 0 0 1 2 3 4 5 6 7 2 0.5 0.25\n1 0 0 1 2 3 4 5 6 7 2 1 1\n0 1 0 1 2 3 4 5 6 7 2 0 1\n3 0 1 2\n"
    mesh = he.read_ply(write(tmp_path, "g.ply", ply(header, body)))
    vd = mesh.vertex_data
    assert list(vd) == ["nx", "ny", "nz", "a", "a_2", "b_1", "uv"]
    assert vd["a"].shape == (3, 2) and vd["a"].dtype == np.int32
    assert vd["nz"].dtype == np.float64 and vd["uv"].shape == (3, 2)
    np.testing.assert_array_equal(vd["uv"], [[0.5, 0.25], [1, 1], [0, 1]])


def test_ply_ragged_list_property_is_skipped_with_a_warning(tmp_path):
    header = VERTEX_XYZ + ["element face 2", "property list uchar int vertex_indices",
                           "property list uchar float corners"]
    body = SQUARE_PLY_ASCII.replace(b"3 0 1 2\n", b"3 0 1 2 2 0.5 0.5\n").replace(b"3 0 2 3\n",
                                                                                    b"3 0 2 3 1 0.5\n")
    with pytest.warns(UserWarning, match="face list property 'corners' has rows of 1 to 2 values"):
        mesh = he.read_ply(write(tmp_path, "r.ply", ply(header, body)))
    assert "corners" not in mesh.face_data and mesh.n_faces == 2


PROPERTY_ERRORS = {
    "not_an_integer": (["property uchar red"], "0 0 0 1\n1 0 0 2.5\n0 1 0 3\n",
                       "p.ply:12: malformed 'vertex' row '1 0 0 2.5': property 'red' (uchar) is '2.5', "
                       "not an integer"),
    "out_of_range": (["property uchar red"], "0 0 0 1\n1 0 0 256\n0 1 0 3\n",
                     "p.ply:12: malformed 'vertex' row '1 0 0 256': property 'red' (uchar) is 256, outside 0..255"),
    "not_a_number": (["property double q"], "0 0 0 1\n1 0 0 abc\n0 1 0 3\n",
                     "p.ply:12: malformed 'vertex' row '1 0 0 abc': property 'q' (double) is 'abc', not a number"),
    "too_large_for_float32": (["property float q"], "0 0 0 1\n1 0 0 1e39\n0 1 0 3\n",
                              "property 'q' (float) is 1e39, too large for a float32"),
    "missing_value": (["property uchar red", "property float q"], "0 0 0 1 0.5\n1 0 0 2\n0 1 0 3 1\n",
                      "p.ply:13: malformed 'vertex' row '1 0 0 2': the row ends before property 'q' (4 values)"),
    "extra_value": (["property uchar red"], "0 0 0 1\n1 0 0 2 7\n0 1 0 3\n",
                    "p.ply:12: malformed 'vertex' row '1 0 0 2 7': 5 values, the header declares 4 (x, y, z, red)"),
    "two_sources_of_one_name": (["property float normal", "property float nx", "property float ny",
                                 "property float nz"], "0 0 0 1 1 1 1\n1 0 0 1 1 1 1\n0 1 0 1 1 1 1\n",
                                "p.ply:3: PLY vertex properties normal and nx ny nz would both be "
                                "vertex_data['normal']"),
}


@pytest.mark.parametrize("case", sorted(PROPERTY_ERRORS))
def test_ply_bad_property_data_names_property_and_line(tmp_path, case):
    extra, rows, message = PROPERTY_ERRORS[case]
    header = ["element vertex 3", "property float x", "property float y", "property float z", *extra,
              "element face 1", "property list uchar int vertex_indices"]
    path = write(tmp_path, "p.ply", ply(header, (rows + "3 0 1 2\n").encode()))
    with pytest.raises(MeshFileError) as info:
        he.read_ply(path)
    assert message in str(info.value)


def test_ply_bad_face_property_names_property_and_line(tmp_path):
    header = ["element vertex 3", "property float x", "property float y", "property float z",
              "element face 1", "property list uchar int vertex_indices", "property int label"]
    path = write(tmp_path, "p.ply", ply(header, b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2 1.0\n"))
    with pytest.raises(MeshFileError, match=r"p\.ply:14: malformed 'face' row '3 0 1 2 1\.0': "
                                            r"property 'label' \(int\) is '1\.0', not an integer"):
        he.read_ply(path)


WRITE_ERRORS = {
    "complex": ("vertex", "c", np.ones(4, complex), "vertex attribute 'c' has dtype complex128, which PLY cannot"),
    "strings": ("vertex", "s", np.array(list("abcd")), "vertex attribute 's' has dtype <U1"),
    "float16": ("face", "h", np.ones(4, np.float16), "face attribute 'h' has dtype float16"),
    "int64_out_of_range": ("vertex", "big", np.array([0, 2**40, 0, 0]),
                           "vertex attribute 'big' has the value 1099511627776 in row 1, outside the range "
                           "of a PLY int"),
    "three_dimensions": ("vertex", "t", np.ones((4, 2, 2)), "vertex attribute 't' has shape (4, 2, 2)"),
    "no_columns": ("vertex", "e", np.ones((4, 0)), "vertex attribute 'e' has shape (4, 0)"),
    "space_in_name": ("vertex", "div X", np.ones(4), "vertex attribute 'div X' cannot be a PLY property name"),
    "position_name": ("vertex", "x", np.ones(4), "vertex attribute 'x': PLY property 'x' is reserved"),
    "index_name": ("face", "vertex_indices", np.ones(4), "PLY property 'vertex_indices' is reserved"),
    "looks_like_a_vector": ("vertex", "u_0", np.ones(4), "vertex attribute 'u_0' would not read back as itself"),
}


@pytest.mark.parametrize("case", sorted(WRITE_ERRORS))
def test_write_ply_bad_attribute_names_it(tmp_path, case):
    element, key, values, message = WRITE_ERRORS[case]
    mesh = shapes.tetrahedron()                     # 4 vertices, 4 faces
    (mesh.vertex_data if element == "vertex" else mesh.face_data)[key] = values
    with pytest.raises(MeshFileError) as info:
        he.write_ply(tmp_path / "w.ply", mesh)
    assert str(tmp_path / "w.ply") in str(info.value) and message in str(info.value)
    assert not (tmp_path / "w.ply").exists()


def test_write_ply_column_written_twice(tmp_path):
    mesh = shapes.tetrahedron()
    mesh.vertex_data["p"] = np.ones((4, 2))
    mesh.vertex_data["p_0"] = np.ones(4)
    with pytest.raises(MeshFileError, match="PLY property 'p_0' is written twice"):
        he.write_ply(tmp_path / "w.ply", mesh)


def test_write_ply_wrong_row_count_names_the_attribute(tmp_path):
    """A mesh-like object whose attribute has the wrong number of rows (AttributeStore itself refuses)."""
    mesh = shapes.tetrahedron()

    class Wrapped:
        positions = mesh.positions
        fv_indices = mesh.fv_indices
        face_sizes = mesh.face_sizes
        vertex_data = {"u": np.ones(3)}
        face_data = {}

    with pytest.raises(MeshFileError, match=r"vertex attribute 'u' needs one row per vertex \(4 rows\), got 3"):
        he.write_ply(tmp_path / "w.ply", Wrapped())


# ------------------------------------------------------------------ PLY attributes against OpenMesh
def openmesh_colour_mesh():
    mesh = shapes.icosphere(2)
    rng = np.random.default_rng(5)
    mesh.vertex_data["normal"] = rng.standard_normal((mesh.n_vertices, 3)).astype(np.float32)
    mesh.vertex_data["color"] = rng.integers(0, 256, (mesh.n_vertices, 3)).astype(np.uint8)
    mesh.face_data["color"] = rng.integers(0, 256, (mesh.n_faces, 3)).astype(np.uint8)
    return mesh


@pytest.mark.parametrize("encoding", sorted(ENCODINGS))
def test_openmesh_reads_our_normals_and_colours(tmp_path, encoding):
    om = require_package("openmesh", "openmesh", reason="openmesh is needed for the PLY property cross-check")
    mesh = openmesh_colour_mesh()
    he.write_ply(tmp_path / "a.ply", mesh, **ENCODINGS[encoding])
    theirs = om.read_trimesh(str(tmp_path / "a.ply"), vertex_normal=True, vertex_color=True, face_color=True)
    np.testing.assert_array_equal(theirs.face_vertex_indices(), mesh.fv_indices())
    np.testing.assert_array_equal(theirs.vertex_normals(), mesh.vertex_data["normal"])
    # OpenMesh keeps colours as floats in [0, 1]: 255 times them gives our bytes back
    np.testing.assert_array_equal(np.rint(theirs.vertex_colors()[:, :3] * 255), mesh.vertex_data["color"])
    np.testing.assert_array_equal(np.rint(theirs.face_colors()[:, :3] * 255), mesh.face_data["color"])


@pytest.mark.parametrize("binary", [False, True])
@pytest.mark.parametrize("float_colours", [False, True])
def test_we_read_openmesh_normals_and_colours(tmp_path, binary, float_colours):
    om = require_package("openmesh", "openmesh", reason="openmesh is needed for the PLY property cross-check")
    he.write_ply(tmp_path / "a.ply", openmesh_colour_mesh())
    theirs = om.read_trimesh(str(tmp_path / "a.ply"), vertex_normal=True, vertex_color=True, face_color=True)
    om.write_mesh(str(tmp_path / "om.ply"), theirs, binary=binary, vertex_normal=True, vertex_color=True,
                  face_color=True, color_float=float_colours, color_alpha=float_colours)
    ours = he.read_ply(tmp_path / "om.ply")
    np.testing.assert_array_equal(ours.fv_indices(), theirs.face_vertex_indices())
    assert list(ours.vertex_data) == ["normal", "color"] and list(ours.face_data) == ["color"]
    # OpenMesh's ASCII writer prints 6 significant digits; its binary writer is exact
    rtol, atol = (0, 0) if binary else (1e-5, 1e-6)
    np.testing.assert_allclose(ours.vertex_data["normal"], theirs.vertex_normals(), rtol=rtol, atol=atol)
    np.testing.assert_allclose(ours.positions, theirs.points(), rtol=rtol, atol=atol)
    for colours, expected in ((ours.vertex_data["color"], theirs.vertex_colors()),
                              (ours.face_data["color"], theirs.face_colors())):
        if float_colours:                                     # float red green blue alpha
            assert colours.dtype == np.float32 and colours.shape[1] == 4
            np.testing.assert_allclose(colours, expected, rtol=rtol, atol=atol)
        else:                                                 # uchar red green blue
            assert colours.dtype == np.uint8 and colours.shape[1] == 3
            np.testing.assert_array_equal(colours, np.rint(expected[:, :3] * 255))
