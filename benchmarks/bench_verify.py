"""Benchmark: exhaustive verification of the three sensors at (m, n) = (4, 2), and the paper's (16, 3).

Run on demand: ``python benchmarks/bench_verify.py``.  Prints wall times; the first call in a
fresh process includes loading numba's cache (or compiling, the very first time).
"""
import time

from hsa_theory.grid import Grid
from hsa_theory.verify import decision_records, verify


def timed(fn, *a, **k):
    t0 = time.perf_counter()
    r = fn(*a, **k)
    return r, time.perf_counter() - t0


def main() -> None:
    _, warm = timed(verify, 2, 2, "full", method="exhaustive")
    print(f"warm-up (numba cache load or compile): {warm:.2f} s")
    total = 0.0
    for s in ("full", "reduced", "faulty"):
        v, dt = timed(verify, 4, 2, s, method="exhaustive")
        total += dt
        print(f"(4, 2) {s:8s} exhaustive, own solve: {dt:6.2f} s  ({v['states_checked']:,} states)")
    print(f"(4, 2) three sensors, one solve each:  {total:6.2f} s")
    rec, dt_rec = timed(decision_records, Grid(4, 2), "exhaustive")
    dt_chk = sum(timed(verify, 4, 2, s, method="exhaustive", records=rec)[1] for s in ("full", "reduced", "faulty"))
    print(f"(4, 2) three sensors, shared solve:    {dt_rec + dt_chk:6.2f} s  (records {dt_rec:.2f} s)")
    rec, dt_rec = timed(decision_records, Grid(16, 3), "symmetry")
    dt = sum(timed(verify, 16, 3, s, method="symmetry", records=rec)[1]
             for s in ("full", "reduced", "faulty", "lookahead", "deictic"))
    print(f"(16, 3) five abstractions by symmetry: {dt_rec + dt:6.2f} s  (records {dt_rec:.2f} s)")


if __name__ == "__main__":
    main()
