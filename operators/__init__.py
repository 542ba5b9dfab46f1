"""Discrete differential operators on triangle meshes (the CGDI practical, questions 2-6).

>>> from halfedge import shapes
>>> from halfedge import operators as ops
>>> mesh = shapes.icosphere(2)
>>> L = ops.cotan_laplacian(mesh)                 # (V, V) weak cotan Laplacian, PSD
>>> M = ops.mass_matrix(mesh)                     # (V, V) diagonal barycentric areas
>>> f = mesh.positions[:, 2]
>>> g = ops.gradient(mesh, f)                     # (F, 3) per-face gradient
>>> bool(abs(-ops.divergence(mesh, g) - 2 * (L @ f)).max() < 1e-12)   # -div grad = 2 L
True

Modules
-------
:mod:`~halfedge.operators.circulation`
    the practical's code, question by question, as loops over the circulators:
    the per-element geometry (``halfedge_vector``, ``face_area``,
    ``face_normal``, ``halfedge_cotan``, ``vertex_area``) and every operator
    below, one function or field at a time. Read it first.
:mod:`~halfedge.operators.geometry`
    per-face and per-halfedge geometry in bulk: :func:`face_areas`, :func:`face_normals`,
    :func:`edge_vectors`, :func:`corner_angles`, :func:`halfedge_cotans`,
    :func:`edge_cotan_weights`, :func:`vertex_normals`, :func:`degenerate_faces`.
:mod:`~halfedge.operators.vector_calculus`
    :func:`gradient`, :func:`divergence`, :func:`curl`, :func:`rotate` and the
    matrices :func:`gradient_matrix`, :func:`divergence_matrix`, :func:`curl_matrix`.
:mod:`~halfedge.operators.laplacian`
    :func:`cotan_laplacian`, :func:`mass_matrix`, :func:`laplace_beltrami`.
:mod:`~halfedge.operators.curvature`
    curvature (the neighbouring practicals): :func:`angle_defect`,
    :func:`boundary_geodesic_curvature`, :func:`gaussian_curvature`,
    :func:`mean_curvature_normal`, :func:`mean_curvature`,
    :func:`principal_curvatures` (Gauss-Bonnet holds exactly).
:mod:`~halfedge.operators.polygon`
    the same operators on any polygon mesh (de Goes, Butts and Desbrun 2020):
    :func:`polygon_laplacian` (with its ``stabilization``), :func:`polygon_mass_matrix`
    (lumped), :func:`polygon_gradient_matrix`, :func:`polygon_divergence_matrix`,
    :func:`polygon_curl_matrix`, :func:`polygon_rotate` and the per-polygon
    geometry (:func:`polygon_vector_areas`, :func:`polygon_centroids`, ...); equal
    to the cotan operators on triangle meshes.
:mod:`~halfedge.operators.intrinsic`
    the same Laplacian, mass and gradient from edge lengths only (for the
    mesh's lengths, or an intrinsic triangulation's): the cotangent chain
    ``cotangents_from_lengths`` -> ``halfedge_cotans_from_corners`` ->
    ``edge_cotan_weights_from_halfedges`` -> ``laplacian_from_edge_weights``.

Common parameters
-----------------
method : {"vectorized", "circulation"}
    Every operator has two implementations that return the same values (to
    rounding): ``"vectorized"`` (default) works on the halfedge arrays in
    numpy; ``"circulation"`` calls :mod:`~halfedge.operators.circulation`,
    which loops over vertices (or faces, for per-face formulas) with the
    circulators and accumulates the practical's terms one by one. The
    circulation code is the readable specification.
degenerate : {"raise", "clamp"}
    Faces with (near-)zero area or non-finite geometry make cotangents and
    ``1 / area`` infinite: by default the operators raise
    :class:`halfedge.DegenerateGeometryError` naming them; ``"clamp"`` bounds
    their doubled area from below (see :mod:`~halfedge.operators.geometry` and
    :data:`DEGENERACY_TOLERANCE`).

Results that depend only on the mesh (geometry arrays, matrices) are cached
on it with ``mesh.cached``: arrays are returned read-only, sparse matrices as
new ``csr_matrix`` objects sharing read-only buffers (``.copy()`` before
writing). Positions are immutable, so a cache is never stale: move vertices
with ``mesh.with_positions(V)``, which makes a new mesh. The cotan operators
take triangle meshes only: polygon meshes raise
:class:`halfedge.NotATriangleMeshError` (use the ``polygon_*`` operators, or
triangulate with ``mesh.triangulated()``). Sign conventions and the exact
identities: docs/conventions.md.
"""

from . import circulation as circulation, intrinsic as intrinsic, polygon as polygon   # the submodules, as attributes
from ._checks import DEGENERACY_TOLERANCE, METHODS
from .curvature import (
    NORMAL_WEIGHTINGS,
    PrincipalCurvatures,
    angle_defect,
    boundary_geodesic_curvature,
    curvature_normals,
    gaussian_curvature,
    mean_curvature,
    mean_curvature_normal,
    principal_curvatures,
    tangent_frames,
)
from .geometry import (
    corner_angles,
    degenerate_faces,
    edge_cotan_weights,
    edge_vectors,
    face_areas,
    face_normals,
    halfedge_cotans,
    vertex_normals,
)
from .intrinsic import (
    cotan_laplacian_from_lengths,
    cotangents_from_lengths,
    degenerate_triangles_from_lengths,
    edge_cotan_weights_from_halfedges,
    face_areas_from_lengths,
    face_layouts_from_lengths,
    gradient_matrix_from_lengths,
    halfedge_cotans_from_corners,
    laplacian_from_edge_weights,
    mass_matrix_from_lengths,
    vertex_areas_from_lengths,
)
from .polygon import (
    POLYGON_LAPLACIANS,
    degenerate_polygons,
    polygon_areas,
    polygon_centroids,
    polygon_curl,
    polygon_curl_matrix,
    polygon_degree_groups,
    polygon_divergence,
    polygon_divergence_matrix,
    polygon_edge_vectors,
    polygon_face_frames,
    polygon_gradient,
    polygon_gradient_matrix,
    polygon_in_plane_gradient_matrix,
    polygon_laplacian,
    polygon_mass_matrix,
    polygon_normals,
    polygon_rotate,
    polygon_vector_areas,
    virtual_vertex_weights,
)
from .laplacian import MASS_KINDS, cotan_laplacian, laplace_beltrami, mass_matrix
from .vector_calculus import (
    curl,
    curl_matrix,
    divergence,
    divergence_matrix,
    gradient,
    gradient_matrix,
    rotate,
)

__all__ = [
    "DEGENERACY_TOLERANCE",
    "METHODS",
    "MASS_KINDS",
    "face_areas",
    "face_normals",
    "edge_vectors",
    "corner_angles",
    "halfedge_cotans",
    "edge_cotan_weights",
    "vertex_normals",
    "degenerate_faces",
    "gradient",
    "gradient_matrix",
    "divergence",
    "divergence_matrix",
    "curl",
    "curl_matrix",
    "rotate",
    "cotan_laplacian",
    "mass_matrix",
    "laplace_beltrami",
    # curvature (halfedge.operators.curvature)
    "angle_defect",
    "boundary_geodesic_curvature",
    "gaussian_curvature",
    "mean_curvature_normal",
    "mean_curvature",
    "principal_curvatures",
    "curvature_normals",
    "tangent_frames",
    "PrincipalCurvatures",
    "NORMAL_WEIGHTINGS",
    # from edge lengths (halfedge.operators.intrinsic)
    "cotangents_from_lengths",
    "face_areas_from_lengths",
    "degenerate_triangles_from_lengths",
    "halfedge_cotans_from_corners",
    "edge_cotan_weights_from_halfedges",
    "laplacian_from_edge_weights",
    "cotan_laplacian_from_lengths",
    "vertex_areas_from_lengths",
    "mass_matrix_from_lengths",
    "face_layouts_from_lengths",
    "gradient_matrix_from_lengths",
    # polygon meshes (halfedge.operators.polygon, de Goes, Butts and Desbrun 2020)
    "polygon_degree_groups",
    "polygon_vector_areas",
    "polygon_areas",
    "polygon_normals",
    "polygon_centroids",
    "polygon_edge_vectors",
    "degenerate_polygons",
    "polygon_gradient",
    "polygon_gradient_matrix",
    "polygon_face_frames",
    "polygon_in_plane_gradient_matrix",
    "polygon_divergence",
    "polygon_divergence_matrix",
    "polygon_curl",
    "polygon_curl_matrix",
    "polygon_rotate",
    "polygon_laplacian",
    "polygon_mass_matrix",
    "virtual_vertex_weights",
    "POLYGON_LAPLACIANS",
]
