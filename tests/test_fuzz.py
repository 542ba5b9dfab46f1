"""IO fuzzing: 2,000 mutants of OBJ, OFF and PLY (ascii, binary little- and big-endian) files.

Each mutant reads as a valid mesh or raises a MeshError saying where; never
another exception, never a second, never memory beyond a small multiple of
the file size. The long run is ``python -m benchmarks --stage fuzz --count 100000``.
"""

import time

import numpy as np
import pytest

import halfedge as he
from halfedge.testing import fuzz

#: the memory bound of a read: a small multiple of the file size, plus the fixed cost of a small mesh
MEMORY_FACTOR, MEMORY_CONSTANT = fuzz.MEMORY_FACTOR, fuzz.MEMORY_CONSTANT


def test_the_seeds_are_valid_and_cover_every_format(tmp_path):
    seeds = fuzz.seed_files()
    assert sorted(seeds) == ["ascii.ply", "big.ply", "little.ply", "mesh.obj", "mesh.off"]
    meshes = {}
    for name, data in seeds.items():
        (tmp_path / name).write_bytes(data)
        meshes[name] = he.read_mesh(tmp_path / name)
    for mesh in meshes.values():
        np.testing.assert_array_equal(mesh.fv_indices(), meshes["mesh.obj"].fv_indices())
        assert not mesh.is_triangle_mesh()
    np.testing.assert_array_equal(meshes["big.ply"].vertex_data["color"], meshes["little.ply"].vertex_data["color"])
    assert b"binary_big_endian" in seeds["big.ply"] and b"/1/1" in seeds["mesh.obj"]


def test_two_thousand_mutants():
    t0 = time.perf_counter()
    result = fuzz.run(2000, seed=20261217, measure_memory_every=4, time_limit=1.0)
    assert result["outcomes"]["unexpected"] == 0, result["examples"]["unexpected"]
    assert result["outcomes"]["unlocated"] == 0, result["examples"]["unlocated"]
    assert result["hangs"] == 0 and result["slowest_s"] < 1.0, result["examples"]["hangs"]
    largest = max(result["seeds"].values())
    assert result["peak_bytes_max"] <= MEMORY_FACTOR * largest + MEMORY_CONSTANT, result["peak_bytes_max"]
    assert result["over_memory_bound"] == 0
    # the mutants exercise both sides: some still read, most are rejected
    assert result["outcomes"]["read"] > 100 and result["outcomes"]["error"] > 1000
    assert time.perf_counter() - t0 < 60


@pytest.mark.parametrize("name, old, new", [
    ("mesh.off", b"12 9 20", b"2147483647 9 20"),
    ("mesh.off", b"12 9 20", b"12 9223372036854775807 20"),
    ("little.ply", b"element vertex 12", b"element vertex 4611686018427387904"),
    ("big.ply", b"element face 9", b"element face 2147483648"),
    ("ascii.ply", b"element vertex 12", b"element vertex 100000000000"),
    ("little.ply", b"property list uchar int", b"property list uint int"),       # a huge first list length
])
def test_huge_declared_counts_are_checked_before_allocating(name, old, new):
    data = fuzz.seed_files()[name]
    assert old in data
    mutant = data.replace(old, new, 1)
    result = fuzz.check_bytes(mutant, name, measure_memory=True)
    assert result.outcome == "error", result.message
    assert result.peak_bytes <= MEMORY_FACTOR * len(mutant) + MEMORY_CONSTANT
    assert result.seconds < 1.0


def test_a_huge_list_length_in_ascii_ply_is_a_line_error():
    # found by the long run (seed 0, mutant 985): the fast path built a type list of 2^31 entries
    data = fuzz.seed_files()["ascii.ply"]
    header, body = data.split(b"end_header\n")
    lines = body.split(b"\n")
    first_face = next(i for i, line in enumerate(lines) if line.startswith(b"4 "))
    lines[first_face] = b"2147483648" + lines[first_face][1:]
    result = fuzz.check_bytes(header + b"end_header\n" + b"\n".join(lines), "ascii.ply", measure_memory=True)
    assert result.outcome == "error" and "outside 0..255" in result.message, result.message
    assert result.peak_bytes <= MEMORY_FACTOR * len(data) + MEMORY_CONSTANT


def test_the_large_seeds_read_quickly():
    seeds = fuzz.seed_files(large=True)
    for name in ("large.obj", "large.ply"):
        assert len(seeds[name]) > 1 << 16
        result = fuzz.check_bytes(seeds[name], name, measure_memory=True)
        assert result.outcome == "read" and result.seconds < 1.0
        assert result.peak_bytes <= MEMORY_FACTOR * len(seeds[name]) + MEMORY_CONSTANT


def test_a_mutant_is_reproducible():
    seeds = fuzz.seed_files()
    a = list(fuzz.mutants(seeds, np.random.default_rng(3), 50))
    b = list(fuzz.mutants(seeds, np.random.default_rng(3), 50))
    assert a == b and len({m[1] for m in a}) > 40


def test_every_mutation_changes_the_file():
    seeds = fuzz.seed_files()
    rng = np.random.default_rng(1)
    for kind in fuzz.MUTATIONS:
        changed = sum(fuzz.mutate(seeds[name], rng, 1, kinds=[kind])[0] != seeds[name]
                      for name in seeds for _ in range(10))
        assert changed >= 25, kind


def test_the_fuzz_stage_writes_its_report_where_the_benchmark_report_includes_it(tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    from benchmarks.report import fuzz_section

    assert fuzz_section(tmp_path / "benchmarks") == []
    root = Path(__file__).resolve().parents[1]
    done = subprocess.run([sys.executable, "-m", "benchmarks", "--stage", "fuzz", "--count", "30", "--out",
                           str(tmp_path)], cwd=root, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert (tmp_path / "benchmarks" / "fuzz.md").exists() and (tmp_path / "benchmarks" / "fuzz.json").exists()
    section = fuzz_section(tmp_path / "benchmarks")
    assert section[0] == "## IO fuzzing"
    assert "| unexpected exception | 0 |" in section
    assert any(line.startswith("30 mutants") for line in section)
