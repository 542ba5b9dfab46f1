"""Benchmarks and accuracy report of pyhalfedge against its peers.

One entry point runs every stage (OBJ read, mesh build, circulation, bulk
neighbourhood arrays, L + M, gradient, heat-method precompute / per-source /
100 sources, Laplace Dirichlet solve) on meshes of growing size, interleaved
with openmesh-python, libigl, potpourri3d and gpytoolbox in the same process,
measures heat-method accuracy against exact polyhedral geodesics
(pygeodesic), great-circle and Euclidean distances, and writes a Markdown
report, a JSON file with every raw number and matplotlib plots::

    python -m benchmarks --quick                    # smoke test, < 2 minutes
    python -m benchmarks --sizes medium --out docs  # the committed docs/benchmarks.md

The older single-topic scripts (``bench_core.py``, ``bench_io.py``,
``bench_operators.py``, ``bench_linear.py``, ``bench_heat.py``) stay as they
are for focused measurements.
"""
