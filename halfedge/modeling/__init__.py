"""Modeling on the half-edge core: subdivision, decimation, remeshing, hole filling.

>>> from halfedge import modeling, shapes
>>> fine = modeling.loop_subdivide(shapes.icosphere(1), levels=1)
>>> fine.n_faces
320

Every function returns a new mesh (or a ``(mesh, maps)`` tuple where the
index maps matter) and never changes its argument; ``vertex_data`` and
``face_data`` follow (:mod:`halfedge.modeling.carry`). See docs/modeling.md.
"""

from .decimation import METRICS, DecimationMaps, decimate, minimum_faces
from .holes import fill_holes, triangulate_loop
from .quality import hausdorff_distance, mesh_quality
from .remeshing import feature_edges, remesh
from .subdivision import (
    LOOP_WEIGHTS,
    catmull_clark,
    catmull_clark_matrix,
    loop_matrix,
    loop_subdivide,
    sqrt3_matrix,
    sqrt3_subdivide,
)

__all__ = [
    "loop_subdivide",
    "loop_matrix",
    "catmull_clark",
    "catmull_clark_matrix",
    "sqrt3_subdivide",
    "sqrt3_matrix",
    "LOOP_WEIGHTS",
    "decimate",
    "DecimationMaps",
    "minimum_faces",
    "METRICS",
    "remesh",
    "feature_edges",
    "fill_holes",
    "triangulate_loop",
    "mesh_quality",
    "hausdorff_distance",
]
