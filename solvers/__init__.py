"""Sparse linear solvers and the PDEs of the practical (Q7-Q12).

================================  ==========================================================
:func:`factorize`                 factor a sparse SPD matrix once (backends scipy, cholespy,
                                  pardiso, amg), ``.solve(b)`` for (n,) or (n, k)
:func:`factorize_shared`          several SPD matrices at once, one PARDISO analysis shared
:class:`DirichletSolver`          ``A x = b`` with ``x[fixed] = values``, fixed rows eliminated
:func:`solve_dirichlet`           one-shot version
:func:`solve_laplace`             harmonic interpolation ``L u = 0``, ``u = g`` on fixed vertices
:func:`solve_poisson`             ``L u = M f`` with Dirichlet data or the zero-mean rule
:func:`heat_diffusion`            backward Euler steps ``(M + t L) U = M U0``
:func:`geodesics_in_heat`         the heat method for geodesic distance as the paper's steps
                                  (the readable reference, on the practical's operators)
:class:`HeatGeodesics`            the heat method, prefactored, batched and robust
:func:`geodesic_distance`         one-shot heat-method distance
:func:`laplacian_smooth`          explicit (umbrella or cotan) smoothing; :func:`taubin_smooth`,
                                  :func:`implicit_smooth` (Desbrun et al. 1999),
                                  :func:`conformal_mean_curvature_flow` (Kazhdan et al. 2012)
:func:`tutte_embedding`           a disk onto a circle / square (mean-value, uniform, cotan
                                  weights); :func:`harmonic_map`, :func:`lscm`,
                                  :func:`parameterization_distortion`
:func:`laplacian_eigenpairs`      smallest eigenpairs of ``L phi = lambda M phi`` (shift-invert on
                                  a factorization); :func:`heat_kernel_signature`
================================  ==========================================================

Conventions: ``L`` is the weak cotan Laplacian (positive semi-definite),
``M`` the lumped mass matrix; the smooth (negative semi-definite) Laplace-Beltrami
operator is discretised by ``-M^{-1} L``, the practical's ``Delta_cotan = M^{-1} L``
being its negative (docs/conventions.md).
"""

from .linear import (DirichletSolver, Factorization, auto_backend, available_backends, backend_available, factorize,
                     factorize_shared, solve_dirichlet)
from .laplace import heat_diffusion, solve_laplace, solve_poisson
from .heat import (BOUNDARY_CONDITIONS, HeatGeodesics, HeatUnderflowError, HeatUnderflowWarning, geodesic_distance,
                   parse_sources, source_points)
from .heat_reference import geodesics_in_heat
from .parameterization import (
    BOUNDARY_SHAPES,
    TUTTE_WEIGHTS,
    Distortion,
    boundary_loop_positions,
    harmonic_map,
    lscm,
    mean_value_weights,
    parameterization_distortion,
    tutte_embedding,
)
from .spectra import EIGEN_METHODS, Eigenpairs, heat_kernel_signature, laplacian_eigenpairs
from .smoothing import (
    BOUNDARY_MODES,
    SMOOTHING_WEIGHTS,
    ShapeChange,
    conformal_mean_curvature_flow,
    enclosed_volume,
    implicit_smooth,
    laplacian_smooth,
    shape_change,
    surface_area,
    taubin_smooth,
)

__all__ = [
    "parse_sources",
    "source_points",
    "factorize",
    "factorize_shared",
    "Factorization",
    "available_backends",
    "backend_available",
    "auto_backend",
    "DirichletSolver",
    "solve_dirichlet",
    "solve_laplace",
    "solve_poisson",
    "heat_diffusion",
    "HeatGeodesics",
    "HeatUnderflowError",
    "HeatUnderflowWarning",
    "BOUNDARY_CONDITIONS",
    "geodesic_distance",
    "geodesics_in_heat",
    # smoothing
    "laplacian_smooth",
    "taubin_smooth",
    "implicit_smooth",
    "conformal_mean_curvature_flow",
    "shape_change",
    "ShapeChange",
    "surface_area",
    "enclosed_volume",
    "SMOOTHING_WEIGHTS",
    "BOUNDARY_MODES",
    # parameterization
    "tutte_embedding",
    "harmonic_map",
    "lscm",
    "mean_value_weights",
    "boundary_loop_positions",
    "parameterization_distortion",
    "Distortion",
    "BOUNDARY_SHAPES",
    "TUTTE_WEIGHTS",
    # spectra
    "laplacian_eigenpairs",
    "heat_kernel_signature",
    "Eigenpairs",
    "EIGEN_METHODS",
]
