"""CPU time of one state point through the program and through Python.

    python3 python/bench/run.py [RHEODISK_PROGRAM] [--repeat R] [--strain S]

Runs the default state point for strain S (default 10) R times (default 2)
each way, alternating, and prints the CPU seconds of each, the median ratio
Python / program, and the time to get the positions of N = 1e5 disks. The
program defaults to target/release/rheodisk.
"""

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np

import rheodisk


def children_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("program", nargs="?", default="target/release/rheodisk")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--strain", type=float, default=10.0)
    args = ap.parse_args()
    cfg = rheodisk.make_config({"run": {"strain": args.strain, "transient": 0.2 * args.strain}})
    work = tempfile.mkdtemp(prefix="rheodisk-bench-")
    ron = os.path.join(work, "point.ron")
    with open(ron, "w") as f:
        f.write(rheodisk.to_ron(cfg))
    cli, py = [], []
    for k in range(args.repeat):
        before = children_cpu()
        subprocess.run([args.program, "run", ron, "--out", os.path.join(work, f"cli{k}"), "--quiet"],
                       check=True, stdout=subprocess.DEVNULL)
        cli.append(children_cpu() - before)
        t = time.process_time()
        sim = rheodisk.Simulation(cfg, progress=False)
        sim.relax()
        sim.run(strain=args.strain)
        py.append(time.process_time() - t)
        print(f"run {k}: program {cli[-1]:.2f} s, Python {py[-1]:.2f} s CPU", flush=True)
    ratio = float(np.median(np.array(py) / np.array(cli)))
    print(f"Python / program: {ratio:.3f} (median of {args.repeat})")
    big = rheodisk.Simulation(n=100_000, relax=None, progress=False)
    big.run(steps=1)
    ts = []
    for _ in range(20):
        t = time.perf_counter()
        big.positions
        ts.append(time.perf_counter() - t)
    print(f"positions of N = 1e5: median {1e3 * np.median(ts):.2f} ms")


if __name__ == "__main__":
    sys.exit(main())
