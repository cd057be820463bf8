#!/usr/bin/env python3
"""The overlaps of a run's contacts, from its checkpoint: how small they are
against the spacing of a floating-point format (docs/performance.md, "Not
tried, and why").

    python3 benches/overlaps.py RUN_OR_POINT_DIR/checkpoint.json [...]

Lees-Edwards boxes only; all pairs at once (numpy), so N up to a few
thousand. A contact is a pair with `d_ij - r > 0`, `d_ij` the mean diameter.
"""
import json
import sys

import numpy as np

F32_SPACING = 2.0**-23  # of a position in [1, 2) d_s


def overlaps(path):
    state = json.load(open(path))["state"]
    box, parts = state["boundary"], state["particles"]
    if "offset" not in box:
        sys.exit(f"{path}: not a Lees-Edwards box (boundary has {sorted(box)})")
    pos = np.array(parts["pos"], dtype=float)
    diam = np.array(parts["diameter"], dtype=float)
    if len(diam) > 5000:
        sys.exit(f"{path}: N = {len(diam)}; this all-pairs count is for N <= 5000")
    lx, ly, strain = box["lx"], box["ly"], box["strain"]
    dx = pos[:, None, 0] - pos[None, :, 0]
    dy = pos[:, None, 1] - pos[None, :, 1]
    images = np.round(dy / ly)
    dx -= images * strain * ly
    dy -= images * ly
    dx -= np.round(dx / lx) * lx
    upper = np.triu_indices(len(diam), 1)
    dij = (0.5 * (diam[:, None] + diam[None, :]))[upper]
    delta = dij - np.hypot(dx, dy)[upper]
    inside = delta > 0
    return len(diam), delta[inside], dij[inside]


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    print("| checkpoint | contacts | z | median overlap / d_ij | mean overlap | "
          f"contacts below {F32_SPACING:.1e} |")
    print("|---|---|---|---|---|---|")
    for path in sys.argv[1:]:
        n, delta, dij = overlaps(path)
        if len(delta) == 0:
            print(f"| {path} | 0 | 0 | | | |")
            continue
        below = np.mean(delta < F32_SPACING) * 100
        print(f"| {path} | {len(delta)} | {2 * len(delta) / n:.3f} | "
              f"{np.median(delta / dij):.2e} | {delta.mean():.2e} | {below:.0f} % |")


if __name__ == "__main__":
    main()
