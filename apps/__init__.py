"""The ``halfedge`` command line apps (``halfedge.apps``): one subcommand per
question of the CGDI practical, thin layers over :mod:`halfedge`,
:mod:`halfedge.operators` and :mod:`halfedge.solvers` that print numbers,
write PNG pictures (headless EGL) or open a polyscope window.

Entry point: :func:`halfedge.apps.cli.main` (console script ``halfedge``).
"""
