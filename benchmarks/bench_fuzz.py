"""The ``fuzz`` stage: a long run of the IO mutation fuzzer (:mod:`halfedge.testing.fuzz`).

``python -m benchmarks --stage fuzz --count 100000`` reads that many mutants
of the OBJ, OFF and PLY (ascii, binary little- and big-endian) seed files
and writes ``DIR/fuzz.md`` and ``DIR/benchmarks/fuzz.json``: the number of
mutants, the outcomes (read, located MeshError, unlocated MeshError,
unexpected exception, hang), the slowest read, the peak memory of a read
(tracemalloc, every ``--fuzz-memory-every``-th mutant) and of the process.
No timing rows and no peers: the figures go in the report as they are.
"""

from __future__ import annotations

import json
from pathlib import Path

from halfedge.testing import fuzz

__all__ = ["run_fuzz", "write_fuzz_report"]


#: address-space limit of the process during the run, so that a runaway allocation is a MemoryError
#: (an "unexpected" outcome, reported) instead of the kernel killing the whole run
ADDRESS_SPACE_LIMIT = 3 << 30


def run_fuzz(count: int, seed: int, log, memory_every: int = 10) -> dict:
    log(f"fuzz: {count} mutants of {', '.join(sorted(fuzz.seed_files(large=True)))} (seed {seed}), address space "
        f"limited to {ADDRESS_SPACE_LIMIT >> 30} GiB")
    try:
        import resource
        previous = resource.getrlimit(resource.RLIMIT_AS)
        resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE_LIMIT, previous[1]))
    except (ImportError, ValueError, OSError):  # pragma: no cover - no limit there
        previous = None
    try:
        result = fuzz.run(count, seed=seed, measure_memory_every=memory_every, time_limit=1.0, log=log, large=True)
    finally:
        if previous is not None:
            resource.setrlimit(resource.RLIMIT_AS, previous)
    log(f"fuzz: {result['count']} mutants in {result['seconds']:.0f} s: {result['outcomes']}; "
        f"{result['hangs']} over 1 s (slowest {result['slowest_s']:.3f} s); peak memory of a read "
        f"{result['peak_bytes_max'] / 1024:.0f} KiB, {result['over_memory_bound']} reads over {result['memory_bound']} "
        f"(largest ratio on files >= 64 KB: {result['peak_ratio_max']:.1f}x); process peak RSS "
        f"{result['process_max_rss_mb']:.0f} MB")
    return result


def write_fuzz_report(out: Path, result: dict) -> Path:
    out = Path(out)
    (out / "benchmarks").mkdir(parents=True, exist_ok=True)
    (out / "benchmarks" / "fuzz.json").write_text(json.dumps(result, indent=1, default=str))
    o = result["outcomes"]
    lines = [
        "# IO fuzzing",
        "",
        f"{result['count']:,} mutants (seed {result['seed']}) of the seed files "
        + ", ".join(f"`{k}` ({v} bytes)" for k, v in result["seeds"].items())
        + f", read with `halfedge.read_mesh` (every 5th with `repair=True`) in {result['seconds']:.0f} s.",
        "",
        "| outcome | mutants |",
        "|---|---:|",
        f"| read as a valid mesh | {o['read']:,} |",
        f"| MeshError naming the line / offset / element | {o['error']:,} |",
        f"| MeshError not saying where | {o['unlocated']:,} |",
        f"| unexpected exception | {o['unexpected']:,} |",
        f"| stopped by the watchdog | {o['hang']:,} |",
        "",
        f"Reads over 1 s: {result['hangs']} (slowest {result['slowest_s'] * 1e3:.1f} ms). Peak memory of one read "
        f"(tracemalloc, {result['memory_measured']:,} reads measured): {result['peak_bytes_max'] / 1024:.0f} KiB; "
        f"reads over {result['memory_bound']}: {result['over_memory_bound']}; largest peak / file size on files of "
        f"64 KB or more: {result['peak_ratio_max']:.1f}x. Process peak RSS: "
        f"{result['process_max_rss_mb']:.0f} MB.",
    ]
    for kind in ("unexpected", "unlocated", "hangs"):
        for example in result["examples"][kind]:
            lines += ["", f"- {kind}: `{example['seed']}` after {'; '.join(example['mutations'])}: "
                      f"{example.get('message', example.get('seconds'))!s:.300}"]
    path = out / "benchmarks" / "fuzz.md"          # beside its json; the main report includes it
    path.write_text("\n".join(lines) + "\n")
    return path
