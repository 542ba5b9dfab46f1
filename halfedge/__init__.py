"""pyhalfedge: a half-edge mesh structure on numpy arrays, with circulators,
discrete differential operators and the heat method for geodesic distance.

>>> import halfedge as he
>>> mesh = he.shapes.tetrahedron()
>>> list(mesh.adjacent_vertices(0))   # counter-clockwise around the outward normal
[1, 3, 2]
"""

from .errors import *  # noqa: F401,F403
from .errors import __all__ as _error_names
from .mesh import SurfaceMesh
from .io import read_mesh, write_mesh, read_obj, write_obj, read_off, write_off, read_ply, write_ply
from . import shapes
from .repair import repair, RepairReport

__version__ = "0.1.0"

__all__ = [
    "SurfaceMesh",
    "read_mesh", "write_mesh", "read_obj", "write_obj",
    "read_off", "write_off", "read_ply", "write_ply",
    "shapes",
    "repair", "RepairReport",
    *_error_names,
]
