"""Benchmark: a user's Python ``phi`` (the full sensor written out) against the built-in ``full`` sensor.

Both check the same symmetry records of the paper's grid (m = 16, n = 3); the records are computed
once and not timed, so the figures compare what each abstraction adds.  Run on demand:
``python benchmarks/bench_abstraction.py``; it prints both times, their ratio and the load average.
"""
import os
import time

from hsa_theory import Grid, verify, verify_abstraction
from hsa_theory.verify import decision_records


def full_phi(v):
    return (v.holding, v.t, v.level, tuple(o.bits for o in v.octants))


def best_of(k, fn, *a, **kw):
    times = []
    for _ in range(k):
        t0 = time.perf_counter()
        r = fn(*a, **kw)
        times.append(time.perf_counter() - t0)
    return r, min(times)


def main(m: int = 16, n: int = 3, repeats: int = 3) -> None:
    verify(2, 2, "full")  # numba cache load (or compile) outside the timings
    t0 = time.perf_counter()
    rec = decision_records(Grid(m, n), "symmetry")
    print(f"records of m={m}, n={n} by symmetry: {len(rec[0]):,} rows, {time.perf_counter() - t0:.2f} s (not timed below)")
    named, t_named = best_of(repeats, verify, m, n, "full", records=rec)
    mine, t_mine = best_of(repeats, verify_abstraction, Grid(m, n), full_phi, records=rec)
    same = {k: v for k, v in named.items() if k not in ("seconds", "sensor")} == \
           {k: v for k, v in mine.to_dict().items() if k not in ("seconds", "sensor")}
    print(f"built-in 'full':      {t_named:.3f} s (best of {repeats})")
    print(f"Python phi (full):    {t_mine:.3f} s (best of {repeats}); same verdict record: {same}")
    print(f"ratio: {t_mine / t_named:.2f}x; load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs")


if __name__ == "__main__":
    main()
