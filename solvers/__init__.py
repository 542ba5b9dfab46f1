"""Sparse linear solvers and the PDEs of the practical (Q7-Q12).

================================  ==========================================================
:func:`factorize`                 factor a sparse SPD matrix once (backends scipy, cholespy,
                                  pardiso, amg), ``.solve(b)`` for (n,) or (n, k)
:class:`DirichletSolver`          ``A x = b`` with ``x[fixed] = values``, fixed rows eliminated
:func:`solve_dirichlet`           one-shot version
:func:`solve_laplace`             harmonic interpolation ``L u = 0``, ``u = g`` on fixed vertices
:func:`solve_poisson`             ``L u = M f`` with Dirichlet data or the zero-mean rule
:func:`heat_diffusion`            backward Euler steps ``(M + t L) U = M U0``
:func:`geodesics_in_heat`         the heat method for geodesic distance as the paper's steps
                                  (the readable reference, on the practical's operators)
:class:`HeatGeodesics`            the heat method, prefactored, batched and robust
:func:`geodesic_distance`         one-shot heat-method distance
================================  ==========================================================

Conventions: ``L`` is the weak cotan Laplacian (positive semi-definite),
``M`` the lumped mass matrix; the smooth (negative semi-definite) Laplace-Beltrami
operator is discretised by ``-M^{-1} L``, the practical's ``Delta_cotan = M^{-1} L``
being its negative (docs/conventions.md).
"""

from .linear import DirichletSolver, Factorization, auto_backend, available_backends, factorize, solve_dirichlet
from .laplace import heat_diffusion, solve_laplace, solve_poisson
from .heat import (BOUNDARY_CONDITIONS, HeatGeodesics, HeatUnderflowError, HeatUnderflowWarning, geodesic_distance,
                   parse_sources, source_points)
from .heat_reference import geodesics_in_heat

__all__ = [
    "parse_sources",
    "source_points",
    "factorize",
    "Factorization",
    "available_backends",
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
]
