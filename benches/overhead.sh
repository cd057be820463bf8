#!/usr/bin/env bash
# The campaign pipeline's overhead per rate tier (docs/timestep.md,
# "Overhead of the campaign pipeline"): CPU time of each state point of a
# one-chain campaign with paper-quick's base and tiers, run point by point
# with `rheodisk sweep-point`, against `rheodisk bench` at the same rate and
# dt. Both are CPU seconds (user + sys of /usr/bin/time -v), so a host
# shared with other jobs slows them alike; the bench's per-step cost is the
# difference of two runs of different length (its setup, FIRE and warm-up
# cancel).
#
#   benches/overhead.sh [--bin PATH] [--out DIR] [--dt DT]
set -euo pipefail
BIN=rheodisk
OUT=/work/runs/dt-study/overhead
DT=0.2
while [ $# -gt 0 ]; do
    case $1 in
        --bin) BIN=$2; shift 2 ;;
        --out) OUT=$2; shift 2 ;;
        --dt) DT=$2; shift 2 ;;
        *) echo "unknown argument $1" >&2; exit 2 ;;
    esac
done
RATES="1e-2 1e-3 1e-4 1e-5"
mkdir -p "$OUT"
cpu() { awk -F: '/User time|System time/ {s += $2} END {printf "%.3f", s}' "$1"; }

cat > "$OUT/campaign.ron" <<RON
(
    name: "overhead",
    base: (
        potential: HarmonicAttractive(u: 2e-4, eps: 1.0),
        damping: Overlap(b: 2.0),
        integrator: (dt: $DT, skin: 0.5),
        run: (sample_every: 0.01, blocks: 16, checkpoint_every: 0.25),
    ),
    grids: [(phi: [0.82], u: [2e-4], gammadot: [1e-2, 1e-3, 1e-4, 1e-5], n: [1000], seeds: [1])],
    strain: [
        (min_rate: 1e-3, strain: 4.0, transient: 2.0, chained_transient: 1.0),
        (min_rate: 1e-4, strain: 2.0, transient: 1.0, chained_transient: 0.5),
        (min_rate: 0.0, strain: 1.0, transient: 0.5, chained_transient: 0.25),
    ],
    chain_rates: true,
    jobs: 1,
)
RON
rm -rf "$OUT/c"
"$BIN" sweep "$OUT/campaign.ron" --out "$OUT/c" --prepare-only --quiet > /dev/null
echo "| gammadot | point | steps | point CPU s | point ns/atom-step | bench ns/atom-step | overhead |"
echo "|---|---|---|---|---|---|---|"
for g in $RATES; do
    # ids write rates from 1e-3 up in decimal (`gd0.01`), below in exponent form.
    case $g in 1e-2) tag=0.01 ;; 1e-3) tag=0.001 ;; *) tag=$g ;; esac
    id=$(ls "$OUT/c/workspace" | grep "_gd${tag}_")
    nice -n 10 /usr/bin/time -v -o "$OUT/time-$g.txt" "$BIN" sweep-point --campaign "$OUT/c" "$id" --quiet > /dev/null
    steps=$(python3 -c "import json; print(json.load(open('$OUT/c/workspace/$id/summary.json'))['steps'])")
    point_cpu=$(cpu "$OUT/time-$g.txt")
    # bench: the step cost from two lengths (their setup and warm-up cancel).
    short=$(( steps / 4 > 2000 ? steps / 4 : 2000 ))
    long=$(( short * 3 ))
    [ "$long" -gt 400000 ] && long=400000 && short=100000
    for s in $short $long; do
        nice -n 10 /usr/bin/time -v -o "$OUT/bench-$g-$s.txt" "$BIN" bench --n 1000 --dt "$DT" \
            --gammadot "$g" --steps "$s" --warmup 1000 > "$OUT/bench-$g-$s.out"
    done
    python3 - "$g" "$id" "$steps" "$point_cpu" "$(cpu "$OUT/bench-$g-$short.txt")" "$(cpu "$OUT/bench-$g-$long.txt")" "$short" "$long" <<'PY'
import sys
g, pid, steps, pcpu, b1, b2, s1, s2 = sys.argv[1:]
steps, pcpu, b1, b2, s1, s2 = int(steps), float(pcpu), float(b1), float(b2), int(s1), int(s2)
point = pcpu / (steps * 1000) * 1e9
bench = (b2 - b1) / ((s2 - s1) * 1000) * 1e9
print(f"| {g} | {pid} | {steps} | {pcpu:.2f} | {point:.1f} | {bench:.1f} | {100 * (point / bench - 1):+.1f} % |")
PY
done
