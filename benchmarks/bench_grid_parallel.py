"""Speed-up of the exhaustive 10° grid over local workers, and the 5° grid's time (reported, not asserted).

- the 10° grid (110,250 designs, Carmichael & Liu §4.1, 30,000 built-in samples) on 1 and on 2 local
  worker processes of one kernel thread each, blocks of 20,000 designs (target: at least
  1.8 times faster on 2 workers on a 2-core machine); the pool is started and warmed first,
  so the figures are the evaluation alone (the start-up time is printed beside them), with
  the workers' CPU time: equal CPU time on 1 and 2 workers with a speed-up under 2 means the
  machine's cores were busy with other work, not that the work was divided badly;
- with ``--five``: the 5° grid (3,528,000 designs) on the machine's cores, with progress.

Run: ``python benchmarks/bench_grid_parallel.py [--five] [--repeat N]``.
"""

import argparse
import os
import resource
import sys
import time

import numpy as np

from exoopt.cli.grid import GRID_BLOCK, GridModel, grid_block
from exoopt.exo.collision import CollisionModel
from exoopt.exo.design import design_grid
from exoopt.exo.samples import SampleSet
from exoopt.exo.tasks import TASKS
from exoopt.parallel import ProcessExecutor
from exoopt.sampling.so3 import rotation_set


def grid_rom(ex: ProcessExecutor, model: GridModel, G: np.ndarray, label: str = "") -> tuple[np.ndarray, float]:
    """ROM of every design of ``G`` over ``ex``; ``(rom, seconds)``."""
    rom = np.empty(len(G))
    starts = list(range(0, len(G), GRID_BLOCK))
    t0 = time.perf_counter()
    done = 0
    for k, r in ex.imap(grid_block, model, [G[i : i + GRID_BLOCK] for i in starts]):
        rom[starts[k] : starts[k] + GRID_BLOCK] = r
        done += len(r)
        if label:
            el = time.perf_counter() - t0
            line = f"{label}: {done:,}/{len(G):,} designs, {el:.0f} s, {done / el:,.0f} designs/s"
            print(line, flush=True)
    return rom, time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--five", action="store_true", help="also time the 5° grid")
    ap.add_argument("--repeat", type=int, default=2, help="timings of the 10° grid per worker count (best kept)")
    a = ap.parse_args()
    samples = SampleSet.from_quaternions(rotation_set().quaternions, TASKS["full"])
    model = GridModel(samples, 2, 0.0, CollisionModel(), 0.0)
    G = design_grid(10.0)
    load = ", ".join(f"{v:.1f}" for v in os.getloadavg())
    print(f"10° grid: {len(G):,} designs, {samples.n_samples:,} samples, {os.cpu_count()} cores, load average {load}")
    times = {}
    roms = {}
    for n in (1, 2):
        t = time.perf_counter()
        cpu0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        with ProcessExecutor(n, threads=1, explicit=True) as ex:
            ex.map(grid_block, model, [G[:50]] * n)  # start and warm every worker
            start = time.perf_counter() - t
            runs = [grid_rom(ex, model, G) for _ in range(a.repeat)]
            roms[n], times[n] = min(runs, key=lambda r: r[1])  # the fastest repetition (the machine is shared)
        cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (cpu1.ru_utime + cpu1.ru_stime) - (cpu0.ru_utime + cpu0.ru_stime)
        print(
            f"{n} worker(s): {times[n]:.2f} s ({len(G) / times[n]:,.0f} designs/s), pool start {start:.1f} s; "
            f"workers' CPU time {cpu:.1f} s over start and {a.repeat} grids"
        )
    assert np.array_equal(roms[1], roms[2])
    load = ", ".join(f"{v:.1f}" for v in os.getloadavg())
    print(f"speed-up on 2 workers: {times[1] / times[2]:.2f}x (target >= 1.8x); load average now {load}")
    if a.five:
        G5 = design_grid(5.0)
        with ProcessExecutor(os.cpu_count(), threads=1, explicit=True) as ex:
            ex.map(grid_block, model, [G5[:50]] * ex.n_workers)
            rom5, t5 = grid_rom(ex, model, G5, label="5° grid")
        i = int(np.argmax(rom5))
        print(
            f"5° grid: {len(G5):,} designs in {t5:.0f} s ({len(G5) / t5:,.0f} designs/s) on {ex.n_workers} workers; "
            f"best {', '.join(f'{v:g}' for v in G5[i])} deg, ROM {rom5[i]:.2f} %"
        )
    sys.stdout.flush()


if __name__ == "__main__":
    main()
