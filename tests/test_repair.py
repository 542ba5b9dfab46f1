"""halfedge.repair: every defect class alone and all at once gives a valid mesh and a report naming each change."""

import warnings

import numpy as np
import pytest

import halfedge as he
from halfedge import SurfaceMesh, shapes


def soup(mesh):
    """The mesh as a face soup: every face has its own copies of its vertices (in face order)."""
    fv = mesh.fv_indices()
    return mesh.positions[fv.reshape(-1)], np.arange(fv.size).reshape(fv.shape)


def check_maps(vertices, faces, mesh, report, attribute=None, tolerance=0.0):
    """The maps are consistent: output positions are input positions, output faces are input faces' vertices."""
    vertices = np.asarray(vertices, float)
    mesh.validate()
    assert report.vertex_map.shape == (mesh.n_vertices,)
    assert report.face_map.shape == (mesh.n_faces,)
    np.testing.assert_array_equal(mesh.positions, vertices[report.vertex_map])
    # every output face, mapped back to input positions, is the input face up to merging and flipping
    for f_out, f_in in enumerate(report.face_map.tolist()):
        given = vertices[np.asarray(faces[f_in])]
        got = mesh.positions[list(mesh.face_vertices(f_out))]
        if report.flipped[f_out]:
            got = np.vstack([got[:1], got[1:][::-1]])
        assert len(given) == len(got)
        for point in given:   # each input corner is within the merge tolerance of an output corner
            assert np.abs(got - point).max(axis=1).min() <= 2 * tolerance
    if attribute is not None:   # a vertex attribute carried through: here it is the x coordinate
        np.testing.assert_allclose(np.asarray(attribute)[report.vertex_map], mesh.positions[:, 0],
                                   rtol=0, atol=0)


def test_a_valid_mesh_is_unchanged():
    mesh = shapes.torus(8, 6)
    out, report = he.repair(mesh.positions, mesh.fv_indices())
    assert not report and report.changes == [] and str(report) == "repair: nothing to change"
    np.testing.assert_array_equal(out.fv_indices(), mesh.fv_indices())
    np.testing.assert_array_equal(report.vertex_map, np.arange(mesh.n_vertices))


def test_exact_duplicate_vertices_are_merged_and_the_attribute_follows():
    mesh = shapes.icosphere(1)
    V, F = soup(mesh)
    attribute = V[:, 0].copy()
    before = V.copy()
    out, report = he.repair(V, F)
    np.testing.assert_array_equal(V, before)   # the user's data is not changed
    assert (out.n_vertices, out.n_faces) == (mesh.n_vertices, mesh.n_faces)
    assert out.is_closed() and out.genus() == 0
    assert report.counts["merged_vertices"] == V.shape[0] - mesh.n_vertices
    assert "vertex 3 merged into vertex 1 (distance 0)" in report.changes or report.changes[0].startswith("vertex")
    check_maps(V, F, out, report, attribute)


def test_tolerance_merge():
    mesh = shapes.grid(4, 4)
    V, F = soup(mesh)
    V = V + np.random.default_rng(0).uniform(-1e-9, 1e-9, V.shape)
    out, report = he.repair(V, F)
    assert out.n_vertices == V.shape[0]                       # exact: nothing merged
    out, report = he.repair(V, F, merge_tolerance=1e-6)
    assert out.n_vertices == mesh.n_vertices and out.n_boundary_loops == 1
    assert all("merged into vertex" in line for line in report.changes)
    check_maps(V, F, out, report, V[:, 0], tolerance=1e-6)


def test_repeated_and_degenerate_faces_are_removed_and_named():
    V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0]], float)
    faces = [[0, 1, 2], [0, 2, 3], [2, 1, 0], [0, 2, 3], [0, 1, 1], [0, 1], [0, 1, 4]]
    out, report = he.repair(V, faces)
    assert report.face_map.tolist() == [0, 1]
    assert report.changes == [
        "face 2 removed: duplicate of face 0",
        "face 3 removed: duplicate of face 1",
        "face 4 removed: repeats vertex 1 ([0, 1, 1])",
        "face 5 removed: 2 vertices (a face needs 3)",
        "face 6 removed: zero area (vertices [0, 1, 4])",
    ]
    assert report.counts["duplicate_faces"] == 2 and report.counts["degenerate_faces"] == 3
    check_maps(V, faces, out, report)


def test_non_manifold_edge_is_split():
    # a book of three pages on the spine (0, 1)
    V = np.array([[0, 0, 0], [0, 0, 1], [1, 0, 0], [-1, 0.2, 0], [0, 1, 0]], float)
    faces = [[0, 1, 2], [1, 0, 3], [0, 1, 4]]
    with pytest.raises(he.NonManifoldEdgeError):
        SurfaceMesh(V, faces)
    out, report = he.repair(V, faces)
    assert out.n_faces == 3 and out.n_vertices == 7
    assert "edge (0, 1) is shared by 3 faces 0, 1, 2: face 2 detached" in report.changes
    assert "vertex 0 split into 0, 5 (2 fans)" in report.changes
    assert "vertex 1 split into 1, 6 (2 fans)" in report.changes
    check_maps(V, faces, out, report, V[:, 0])


def test_bowtie_vertex_is_split():
    V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0], [2, 1, 0]], float)
    faces = [[0, 1, 3], [1, 4, 5]]
    out, report = he.repair(V, faces)
    assert report.changes == ["vertex 1 split into 1, 6 (2 fans)"]
    assert out.n_vertices == 7 and report.vertex_map.tolist() == [0, 1, 2, 3, 4, 5, 1]
    check_maps(V, faces, out, report, V[:, 0])


def test_closed_bowtie_two_tetrahedra():
    t = shapes.tetrahedron()
    V = np.vstack([t.positions, t.positions[1:] + [3.0, 0, 0]])
    F1 = t.fv_indices()
    F = np.vstack([F1, np.where(F1 == 0, 0, F1 + 3)])
    out, report = he.repair(V, F)
    assert out.n_components == 2 and out.is_closed()
    assert report.changes == ["vertex 0 split into 0, 7 (2 fans)"]
    check_maps(V, F, out, report, V[:, 0])


def test_flipped_faces_flip_back_the_fewest():
    mesh = shapes.icosphere(2)
    F = mesh.fv_indices().copy()
    bad = [3, 17, 100]
    F[bad] = F[bad][:, ::-1]
    with pytest.raises(he.InconsistentOrientationError):
        SurfaceMesh(mesh.positions, F)
    out, report = he.repair(mesh.positions, F)
    assert np.flatnonzero(report.flipped).tolist() == bad
    assert report.changes[0] == f"face 3 flipped (component 0: 3 of {mesh.n_faces} faces flipped)"
    # each flipped face is back to the original (the same cyclic order)
    for f in bad:
        original = mesh.fv_indices()[f].tolist()
        got = list(out.face_vertices(f))
        i = got.index(original[0])
        assert got[i:] + got[:i] == original
    check_maps(mesh.positions, F, out, report)


def test_flipping_the_majority_would_be_more():
    mesh = shapes.grid(3, 3)
    F = mesh.fv_indices()[:, ::-1].copy()      # all flipped but two
    F[[0, 1]] = mesh.fv_indices()[[0, 1]]
    out, report = he.repair(mesh.positions, F)
    assert np.flatnonzero(report.flipped).tolist() == [0, 1]


def test_moebius_strip_is_cut_to_an_orientable_mesh():
    n = 12
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    V = np.concatenate([np.stack([np.cos(t) * (1 + s * np.cos(t / 2)), np.sin(t) * (1 + s * np.cos(t / 2)),
                                  s * np.sin(t / 2)], axis=1) for s in (-0.3, 0.3)])
    faces = []
    for i in range(n):
        j = (i + 1) % n
        a, b = i, n + i
        c, d = (j, n + j) if j else (n + j, j)       # the half twist joins the strip to itself reversed
        faces += [[a, c, d], [a, d, b]]
    out, report = he.repair(V, faces)
    out.validate()
    assert any("cannot be oriented consistently" in line for line in report.changes)
    check_maps(V, faces, out, report, V[:, 0])


def test_isolated_vertices_kept_or_removed():
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [5, 5, 5]], float)
    out, report = he.repair(V, [[0, 1, 2]])
    assert out.n_vertices == 4 and not report
    out, report = he.repair(V, [[0, 1, 2]], remove_unused=True)
    assert out.n_vertices == 3 and report.changes == ["vertex 3 removed: no face uses it"]
    check_maps(V, [[0, 1, 2]], out, report)


def test_every_defect_at_once():
    torus = shapes.torus(10, 6)
    V, F = soup(torus)                                   # duplicated vertices everywhere
    F = F.copy()
    F[[5, 40]] = F[[5, 40]][:, ::-1]                     # flipped faces
    n = V.shape[0]
    extra_v = np.array([[9, 9, 9], [9, 9, 9.0], [10, 9, 9], [9, 10, 9]])
    V = np.vstack([V, extra_v, V[F[0, 0]] + [0, 0, 1]])  # an isolated duplicate pair, a fin apex
    fin = [F[0, 0], F[0, 1], n + 4]                      # a third face on the edge of face 0
    faces = F.tolist() + [F[7].tolist(), F[9][::-1].tolist(), [n, n + 2, n + 3], [n + 1, n + 2, n + 3],
                          fin, [F[3, 0], F[3, 1], F[3, 1]]]
    # a bowtie: a triangle touching the torus at one vertex
    V = np.vstack([V, V[F[20, 0]], V[F[20, 0]] + [0, 2, 0], V[F[20, 0]] + [0, 2, 1]])
    faces.append([n + 5, n + 6, n + 7])
    out, report = he.repair(V, faces)
    out.validate()
    counts = report.counts
    assert counts["merged_vertices"] > 0 and counts["duplicate_faces"] == 3 and counts["degenerate_faces"] == 1
    assert counts["non_manifold_edges"] == 1 and counts["split_vertices"] >= 1 and counts["flipped_faces"] == 2
    text = str(report)
    assert text.splitlines()[0] == report.summary()
    assert f"face {F.shape[0]} removed: duplicate of face 7" in report.changes
    assert f"face {F.shape[0] + 1} removed: duplicate of face 9" in report.changes
    check_maps(V, faces, out, report, V[:, 0])


def test_bad_arguments_raise_mesh_errors():
    V = np.eye(3)
    with pytest.raises(he.IndexOutOfRangeError, match="face 1 uses vertex index 3"):
        he.repair(V, [[0, 1, 2], [0, 1, 3]])
    with pytest.raises(he.NonFiniteCoordinatesError):
        he.repair([[0, 0, np.nan], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    with pytest.raises(he.MeshError, match="merge_tolerance"):
        he.repair(V, [[0, 1, 2]], merge_tolerance=-1)
    with pytest.raises(he.MeshError, match="integer"):
        he.repair(V, np.array([[0.0, 1, 2]]))


def test_empty_input():
    out, report = he.repair(np.zeros((0, 3)), np.zeros((0, 3), dtype=int))
    assert out.n_vertices == 0 and out.n_faces == 0 and not report


def test_read_mesh_repair_warns_with_the_summary(tmp_path):
    path = tmp_path / "book.obj"
    path.write_text("v 0 0 0\nv 0 0 1\nv 1 0 0\nv -1 0.2 0\nv 0 1 0\nf 1 2 3\nf 2 1 4\nf 1 2 5\n")
    with pytest.raises(he.NonManifoldEdgeError, match="book.obj"):
        he.read_mesh(path)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        mesh = he.read_mesh(path, repair=True)
    mesh.validate()
    assert len(caught) == 1 and "book.obj" in str(caught[0].message)
    assert "1 non-manifold edge split, 2 vertices split" in str(caught[0].message)
    good = tmp_path / "good.obj"
    he.write_mesh(good, shapes.tetrahedron())
    with warnings.catch_warnings():
        warnings.simplefilter("error")                  # nothing to repair: no warning
        assert he.read_mesh(good, repair=True).n_faces == 4


def test_read_mesh_repair_carries_ply_attributes(tmp_path):
    mesh = shapes.grid(2, 2)
    V, F = soup(mesh)
    path = tmp_path / "soup.ply"
    p = "ply\nformat ascii 1.0\nelement vertex %d\nproperty float x\nproperty float y\nproperty float z\n" \
        "property float u\nelement face %d\nproperty list uchar int vertex_indices\nproperty int id\nend_header\n" \
        % (V.shape[0], F.shape[0])
    p += "".join(f"{x} {y} {z} {x}\n" for x, y, z in V)
    p += "".join(f"3 {a} {b} {c} {i}\n" for i, (a, b, c) in enumerate(F))
    path.write_text(p)
    with pytest.warns(UserWarning, match="merged vertices"):
        out = he.read_mesh(path, repair=True)
    assert out.n_vertices == mesh.n_vertices
    np.testing.assert_allclose(out.vertex_data["u"], out.positions[:, 0], rtol=0, atol=1e-6)
    np.testing.assert_array_equal(out.face_data["id"], np.arange(out.n_faces))


def test_cli_repair(tmp_path, capsys):
    from halfedge.apps.cli import main

    path = tmp_path / "bowtie.off"
    path.write_text("OFF\n6 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n2 0 0\n2 1 0\n3 0 1 3\n3 1 4 5\n")
    out = tmp_path / "fixed.obj"
    assert main(["repair", str(path), "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "vertex 1 split into 1, 6 (2 fans)" in text and str(out) in text
    mesh = he.read_mesh(out)
    assert mesh.n_vertices == 7 and mesh.n_faces == 2
