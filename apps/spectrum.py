"""``halfedge spectrum MESH -k K``: the smallest eigenpairs of the Laplace-Beltrami operator."""

from __future__ import annotations

import math

import numpy as np

from halfedge import shapes, solvers

from .common import fmt_count, load_mesh, save_fields, warm_up_backend
from .viewer import Viewer

NAME = "spectrum"
HELP = "smallest eigenvalues and eigenfunctions of L phi = lambda M phi (a panel of the first ones)"
DESCRIPTION = """\
The Laplace-Beltrami spectrum (halfedge.solvers.laplacian_eigenpairs):
the K smallest eigenpairs of  L phi = lambda M phi  (L the cotan
Laplacian, M the mass matrix), by shift-invert Lanczos on one
factorization of L - sigma M (sigma slightly below 0). Eigenvalues are
printed with their multiplicities: 0 once per connected component; on the
unit sphere l (l + 1) with multiplicity 2 l + 1 (0, 2, 6, 12, ...), which
the command compares with when the mesh is the default sphere.

Picture: the first eigenfunctions (up to 12) on a blue-red scale, each
with its eigenvalue. Without MESH: the unit sphere (shapes.icosphere(4)).
"""

DEFAULT_SPHERE = ("a unit sphere (shapes.icosphere(4))", lambda: shapes.icosphere(4), "z")

MAX_PANELS = 12


def add_arguments(p) -> None:
    p.add_argument("-k", type=int, default=9, metavar="K", help="number of eigenpairs (default 9)")
    p.add_argument("--mass", choices=("voronoi", "barycentric"), default="voronoi",
                   help="mass matrix (default voronoi)")
    p.add_argument("--panels", type=int, default=None, metavar="N",
                   help=f"eigenfunctions drawn (default min(K, {MAX_PANELS}))")
    p.add_argument("--solver", default="auto", help="linear solver backend of the shift-invert (default auto)")


def clusters(values, rtol: float = 1e-3) -> list:
    """Group nearly equal eigenvalues: [(mean value, multiplicity), ...] in order."""
    groups = []
    for v in values:
        scale = max(abs(v), abs(groups[-1][0]) if groups else 0.0, 1e-12)
        if groups and abs(v - groups[-1][0]) <= rtol * scale + 1e-10:
            mean, count = groups[-1]
            groups[-1] = ((mean * count + v) / (count + 1), count + 1)
        else:
            groups.append((float(v), 1))
    return groups


def report(values, sphere: bool, log) -> list:
    rows = []
    for value, count in clusters(values):
        line = f"{value:.6g}" + (f" (x{count})" if count > 1 else "")
        if sphere:
            degree = round((math.sqrt(1 + 4 * value) - 1) / 2)              # lambda = l (l + 1)
            exact = degree * (degree + 1)
            line += f"   unit sphere: l = {degree}, l (l + 1) = {exact} x{2 * degree + 1}" + (
                f", error {abs(value - exact) / exact:.2%}" if exact else "")
        rows.append(line)
    log.info("  eigenvalues (multiplicity):")
    for line in rows:
        log.info(f"    {line}")
    return rows


def draw(viewer, mesh, values, vectors, n_panels: int, smooth: bool = True) -> None:
    n_panels = max(1, min(n_panels, values.size))
    cols = math.ceil(math.sqrt(n_panels))
    viewer.layout(mesh, n_panels, cols=cols)
    for i in range(n_panels):
        phi = vectors[:, i]
        m = float(np.abs(phi).max()) or 1.0
        s = viewer.surface(f"phi_{i}", mesh, panel=i, smooth=smooth)
        s.add_scalar_quantity(f"phi_{i}", phi, enabled=True, cmap="coolwarm", vminmax=(-m, m))
        viewer.label_above(mesh, f"{i}: {values[i]:.4g}", panel=i)
    viewer.frame()


def run(args, log) -> int:
    mesh, name, up = load_mesh(args.mesh, DEFAULT_SPHERE, log)
    warm_up_backend(args.solver, log, mesh.n_vertices)
    with log.stage(f"{args.k} smallest eigenpairs of L phi = lambda M phi ({fmt_count(mesh.n_vertices)} unknowns, "
                   f"{args.mass} mass)"):
        values, vectors = solvers.laplacian_eigenpairs(mesh, args.k, args.mass, backend=args.solver)
    report(values, args.mesh is None, log)
    if args.save:
        save_fields(args.save, mesh, log, vertex={f"phi_{i}": vectors[:, i] for i in range(values.size)},
                    extra={"eigenvalues": values})
    if not args.no_screenshot or args.show:
        viewer = Viewer.from_args(args, log, up)
        draw(viewer, mesh, values, vectors, args.panels or min(args.k, MAX_PANELS))
        viewer.finish(args, "spectrum.png")
    return 0
