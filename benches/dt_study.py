#!/usr/bin/env python3
"""Tables of docs/timestep.md from the run folders of benches/dt-study.sh.

    python3 benches/dt_study.py /work/runs/dt-study [--markdown]

For every (rate, phi, u) and every dt against the reference dt = 0.05 at the
same seeds (two seeds, their means combined):

- sigma, p, z: the difference in combined standard errors,
  (X_dt - X_ref) / sqrt(err_dt^2 + err_ref^2), each err the summary's block
  error of the seed mean (seed errors added in quadrature, halved);
- the energy balance: the summary's ratio of means, and the closed balance
  `(int P dt - Delta E) / int D dt` over the averaging window: the summary's
  `energy_ledger` (integrated at every step) when the run kept the ledger,
  else from the time series (trapezoidal rule over the samples;
  E = N (e_pot + e_kin)), whose gap `1 - closed` is the scheme's
  discretisation error plus the quadrature's noise;
- the stress autocorrelation time `tau` (strain units; the integral of the
  normalised autocorrelation of sigma over the window up to its first zero);
- the stress drops: every run of consecutive decreases of sigma is one drop
  of size `sum of the decreases`; drops larger than the reference's median
  are compared by their mean (ratio to the reference) and by a two-sample
  Kolmogorov-Smirnov test (numpy only; asymptotic p-value);
- the cost: CPU seconds (user + sys of /usr/bin/time -v, the whole run) per
  atom-step and per unit strain.
Only numpy is needed.
"""
import json
import math
import os
import re
import sys

import numpy as np

REF = 0.05
N_DISKS = 1000


def load_series(path):
    with open(path) as f:
        head = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    return {k: data[:, i] for i, k in enumerate(head)}


def cpu_seconds(path):
    user = sys_ = 0.0
    try:
        with open(path) as f:
            for line in f:
                if "User time (seconds)" in line:
                    user = float(line.split(":")[-1])
                elif "System time (seconds)" in line:
                    sys_ = float(line.split(":")[-1])
    except OSError:
        return float("nan")
    return user + sys_


def closed_balance(ts, lo, hi, blocks=16):
    """Closed balance over samples [lo, hi] and its block error."""
    t, p, d = ts["time"], ts["power_in"], ts["dissipation"]
    e = N_DISKS * (ts["energy_potential"] + ts["energy_kinetic"])

    def closed(a, b):
        ip = np.trapezoid(p[a : b + 1], t[a : b + 1])
        idis = np.trapezoid(d[a : b + 1], t[a : b + 1])
        return (ip - (e[b] - e[a])) / idis

    whole = closed(lo, hi)
    n = (hi - lo) // blocks
    per = np.array([closed(lo + k * n, lo + (k + 1) * n) for k in range(blocks)])
    return whole, per.std(ddof=1) / math.sqrt(blocks)


def autocorr_time(x, dstrain):
    x = x - x.mean()
    n = len(x)
    f = np.fft.rfft(x, 2 * n)
    c = np.fft.irfft(f * np.conj(f))[:n]
    c /= c[0]
    first = np.argmax(c <= 0.0) if np.any(c <= 0.0) else n
    # tau = dstrain (1/2 + sum_{k>=1}^{first-1} c_k)
    return dstrain * (0.5 + c[1:first].sum())


def drops(x):
    dx = np.diff(x)
    out, acc = [], 0.0
    for v in dx:
        if v < 0:
            acc -= v
        elif acc > 0:
            out.append(acc)
            acc = 0.0
    if acc > 0:
        out.append(acc)
    return np.array(out)


def ks(a, b):
    """Two-sample Kolmogorov-Smirnov statistic and asymptotic p-value."""
    a, b = np.sort(a), np.sort(b)
    if len(a) == 0 or len(b) == 0:
        return float("nan"), float("nan")
    grid = np.concatenate([a, b])
    cdf_a = np.searchsorted(a, grid, side="right") / len(a)
    cdf_b = np.searchsorted(b, grid, side="right") / len(b)
    d = np.abs(cdf_a - cdf_b).max()
    ne = len(a) * len(b) / (len(a) + len(b))
    lam = (math.sqrt(ne) + 0.12 + 0.11 / math.sqrt(ne)) * d
    p = 2 * sum((-1) ** (k - 1) * math.exp(-2 * k * k * lam * lam) for k in range(1, 101))
    return d, min(max(p, 0.0), 1.0)


def load_run(folder):
    out = os.path.join(folder, "out")
    with open(os.path.join(out, "summary.json")) as f:
        s = json.load(f)
    ts = load_series(os.path.join(out, "timeseries.csv"))
    lo_strain, hi_strain = s["window"]
    idx = np.nonzero((ts["strain"] >= lo_strain - 1e-9) & (ts["strain"] <= hi_strain + 1e-9))[0]
    lo, hi = idx[0], idx[-1]
    closed, closed_err = closed_balance(ts, lo, hi)
    # A run with the energy ledger (run.energy_ledger) has the closed balance
    # integrated at every step: no quadrature noise.
    ledger = s.get("energy_ledger")
    if ledger is not None:
        closed, closed_err = ledger["closed"], ledger["error"]
    sig = ts["sigma"][lo : hi + 1]
    dstrain = float(np.median(np.diff(ts["strain"])))
    cpu = cpu_seconds(os.path.join(folder, "time.txt"))
    strain_run = s["steps"] * s["gammadot"] * s["dt"]
    return {
        "sigma": (s["sigma"]["mean"], s["sigma"]["err"]),
        "p": (s["pressure"]["mean"], s["pressure"]["err"]),
        "z": (s["z"]["mean"], s["z"]["err"]),
        "ratio": s["energy_balance"],
        "closed": closed,
        "closed_err": closed_err,
        "tau": autocorr_time(sig, dstrain),
        "drops": drops(sig),
        "cpu": cpu,
        "ns_atom_step": cpu / (s["steps"] * s["n"]) * 1e9,
        "cpu_per_strain": cpu / strain_run,
    }


def combine(runs, key):
    m = np.mean([r[key][0] for r in runs])
    e = math.sqrt(sum(r[key][1] ** 2 for r in runs)) / len(runs)
    return m, e


NAME = re.compile(r"phi([0-9.]+)_u([0-9.e-]+)_s(\d+)_dt([0-9.]+)$")


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else "/work/runs/dt-study"
    groups = {}
    for rate_dir in sorted(os.listdir(root)):
        if not rate_dir.startswith("gd"):
            continue
        rate = float(rate_dir[2:])
        for name in sorted(os.listdir(os.path.join(root, rate_dir))):
            m = NAME.match(name)
            folder = os.path.join(root, rate_dir, name)
            if not m or not os.path.exists(os.path.join(folder, "out", "summary.json")):
                continue
            phi, u, seed, dt = float(m[1]), float(m[2]), int(m[3]), float(m[4])
            groups.setdefault((rate, phi, u), {}).setdefault(dt, {})[seed] = load_run(folder)

    dts = sorted({dt for g in groups.values() for dt in g if dt != REF})
    print("## Deviations from dt = 0.05 in combined standard errors (sigma, p, z), seeds combined")
    print()
    head = "| gammadot | phi | u | sigma at dt 0.05 | " + " | ".join(f"dt {dt}: sigma, p, z" for dt in dts) + " |"
    print(head)
    print("|" + "---|" * (4 + len(dts)))
    dev = {dt: {"sigma": [], "p": [], "z": []} for dt in dts}
    per_rate = {}
    bal = {}
    tau_ratio = {dt: [] for dt in dts}
    drop_rows = []
    cost = {}
    for key in sorted(groups):
        rate, phi, u = key
        g = groups[key]
        if REF not in g:
            continue
        ref_seeds = sorted(g[REF])
        ref = [g[REF][s] for s in ref_seeds]
        s_ref = combine(ref, "sigma")
        cells = []
        for dt in dts:
            if dt not in g or sorted(g[dt]) != ref_seeds:
                cells.append("")
                continue
            runs = [g[dt][s] for s in ref_seeds]
            parts = []
            for q in ("sigma", "p", "z"):
                a, b = combine(runs, q), combine(ref, q)
                x = (a[0] - b[0]) / math.hypot(a[1], b[1])
                dev[dt][q].append(x)
                per_rate.setdefault((rate, dt), {"sigma": [], "p": [], "z": []})[q].append(x)
                parts.append(f"{x:+.1f}")
            cells.append(" ".join(parts))
            tr = np.mean([r["tau"] for r in runs]) / np.mean([r["tau"] for r in ref])
            tau_ratio[dt].append(tr)
            # drops: pooled over seeds, larger than the reference's median
            dref = np.concatenate([r["drops"] for r in ref])
            ddt = np.concatenate([r["drops"] for r in runs])
            cut = np.median(dref)
            big_ref, big_dt = dref[dref > cut], ddt[ddt > cut]
            d, pval = ks(big_dt, big_ref)
            drop_rows.append((rate, phi, u, dt, big_dt.mean() / big_ref.mean(), len(big_dt) / len(big_ref), d, pval))
        for dt in [REF] + dts:
            if dt not in g:
                continue
            runs = list(g[dt].values())
            bal.setdefault((rate, dt), []).append(
                (phi, u, np.mean([r["ratio"] for r in runs]), np.mean([r["closed"] for r in runs]),
                 math.sqrt(sum(r["closed_err"] ** 2 for r in runs)) / len(runs)))
            c = cost.setdefault((rate, dt), {"cpu": 0.0, "ns": [], "per_strain": []})
            c["cpu"] += sum(r["cpu"] for r in runs)
            c["ns"] += [r["ns_atom_step"] for r in runs]
            c["per_strain"] += [r["cpu_per_strain"] for r in runs]
        print(f"| {rate:g} | {phi:g} | {u:g} | {s_ref[0]:.3e} +- {s_ref[1]:.1e} | " + " | ".join(cells) + " |")

    def rms(v):
        return math.sqrt(np.mean(np.square(v))) if v else float("nan")

    print()
    print("## Root mean square (mean) of the deviations, sigma / p / z, by rate")
    print()
    print("| gammadot | dt | points | sigma | p | z | largest abs |")
    print("|---|---|---|---|---|---|---|")
    for (rate, dt), d in sorted(per_rate.items(), key=lambda kv: (-kv[0][0], kv[0][1])):
        big = max(max(abs(x) for x in d[q]) for q in d)
        print(f"| {rate:g} | {dt} | {len(d['sigma'])} | " + " | ".join(
            f"{rms(d[q]):.2f} ({np.mean(d[q]):+.2f})" for q in ("sigma", "p", "z")) + f" | {big:.1f} |")

    print()
    print("## Energy balance: ratio of means and closed balance, mean over points (standard error of the mean)")
    print()
    print("| gammadot | dt | points | ratio of means | closed balance | gap 1 - closed |")
    print("|---|---|---|---|---|---|")
    for (rate, dt), rows in sorted(bal.items(), key=lambda kv: (-kv[0][0], kv[0][1])):
        r = np.array([x[2] for x in rows])
        c = np.array([x[3] for x in rows])
        k = len(rows)
        sem = lambda v: v.std(ddof=1) / math.sqrt(len(v)) if len(v) > 1 else float("nan")
        print(f"| {rate:g} | {dt} | {k} | {r.mean():.4f} +- {sem(r):.4f} | {c.mean():.4f} +- {sem(c):.4f} | {100 * (1 - c.mean()):+.2f} % |")

    print()
    print("## Closed balance per point (seeds combined, block errors)")
    print()
    dts_all = [REF] + dts
    print("| gammadot | phi | u | " + " | ".join(f"dt {dt}" for dt in dts_all) + " |")
    print("|" + "---|" * (3 + len(dts_all)))
    table = {}
    for (rate, dt), rows in bal.items():
        for phi, u, _, c, e in rows:
            table.setdefault((rate, phi, u), {})[dt] = (c, e)
    for key in sorted(table):
        row = table[key]
        print(f"| {key[0]:g} | {key[1]:g} | {key[2]:g} | " + " | ".join(
            f"{row[dt][0]:.4f} +- {row[dt][1]:.4f}" if dt in row else "" for dt in dts_all) + " |")

    print()
    print("## Time-series statistics against dt = 0.05")
    print()
    print("| dt | points | tau_sigma / tau_ref: mean (sem) | drops > ref median: mean size / ref | count / ref | KS p < 0.05 |")
    print("|---|---|---|---|---|---|")
    for dt in dts:
        tr = np.array(tau_ratio[dt])
        rows = [r for r in drop_rows if r[3] == dt]
        if not rows:
            continue
        ms = np.array([r[4] for r in rows])
        cn = np.array([r[5] for r in rows])
        low = sum(1 for r in rows if r[7] < 0.05)
        sem = lambda v: v.std(ddof=1) / math.sqrt(len(v)) if len(v) > 1 else float("nan")
        print(f"| {dt} | {len(tr)} | {tr.mean():.3f} ({sem(tr):.3f}) | {ms.mean():.3f} ({sem(ms):.3f}) | {cn.mean():.3f} ({sem(cn):.3f}) | {low} of {len(rows)} |")

    print()
    print("## Cost (CPU user + sys of whole runs, host shared with other jobs)")
    print()
    print("| gammadot | dt | runs | CPU s | ns per atom-step: median | CPU s per unit strain: median |")
    print("|---|---|---|---|---|---|")
    for (rate, dt), c in sorted(cost.items(), key=lambda kv: (-kv[0][0], kv[0][1])):
        print(f"| {rate:g} | {dt} | {len(c['ns'])} | {c['cpu']:.0f} | {np.median(c['ns']):.1f} | {np.median(c['per_strain']):.1f} |")


if __name__ == "__main__":
    main()
