#!/usr/bin/env bash
# The timestep study of docs/timestep.md: state points at slow rates, each at
# dt = 0.05 (the reference) and larger timesteps, same seeds, run with
# `rheodisk run` two at a time under `nice`.
#
#   benches/dt-study.sh [--bin PATH] [--out DIR] [--jobs J] [--only 1e-4|1e-5]
#   python3 benches/dt_study.py DIR          # the tables of docs/timestep.md
#
# Drivers started side by side on the same --out share the work.
#
# In this order: at gammadot = 1e-4 the twelve points phi 0.75 0.82 0.86 0.90 x
# u 0 2e-3 2e-2 (docs/timestep.md's table), then gammadot = 1e-5, then the
# u = 2e-4 points at 1e-4 (not in the table); seeds 1 2,
# dt 0.05 0.2 0.3 0.4. At 1e-4 from a fresh packing: strain 3 with 1 of transient
# (4 with 1.5 at phi 0.82, 0.86, 0.90 with u 0 and at phi 0.75, u 2e-3; 5
# with 1.5 at phi 0.75, u 0).
# At gammadot = 1e-5: the same twelve (phi, u), seeds 1 2, the same dt, strain 0.6 with
# 0.2 of transient, each started from the final state of its seed's
# gammadot = 1e-4, dt = 0.05 run. Samples every 6 time units (sample_every =
# 6 gammadot), a whole number of steps at every dt, so that the time series
# resolves the dissipation's bursts and the closed energy balance can be
# integrated; every run keeps the energy ledger (docs/energy-ledger.md),
# whose closed balance has no quadrature noise. Each run's CPU time goes to its folder's time.txt
# (/usr/bin/time -v).
set -euo pipefail
BIN=${BIN:-rheodisk}
OUT=/work/runs/dt-study
JOBS=2
ONLY=all
while [ $# -gt 0 ]; do
    case $1 in
        --bin) BIN=$2; shift 2 ;;
        --out) OUT=$2; shift 2 ;;
        --jobs) JOBS=$2; shift 2 ;;
        --only) ONLY=$2; shift 2 ;;
        *) echo "unknown argument $1" >&2; exit 2 ;;
    esac
done
DTS="0.05 0.2 0.3 0.4"
SEEDS="1 2"

# One run: folder, rate, phi, u, seed, dt, strain, transient, sample_every, start.
write_run() {
    local dir=$1 g=$2 phi=$3 u=$4 seed=$5 dt=$6 strain=$7 transient=$8 every=$9 start=${10}
    mkdir -p "$dir"
    local start_field=""
    [ -n "$start" ] && start_field="start: Some(\"$start\"),"
    cat > "$dir/run.ron" <<RON
(
    system: (n: 1000, phi: $phi),
    potential: HarmonicAttractive(u: $u),
    shear_rate: $g,
    integrator: (dt: $dt),
    run: (strain: $strain, transient: $transient, sample_every: $every, blocks: 16, checkpoint_every: 0.5, energy_ledger: true),
    $start_field
    seed: $seed,
)
RON
}

# (phi, u) at gammadot = 1e-4: the twelve of phi x {0, 2e-3, 2e-2} first,
# the u = 2e-4 points last (after the gammadot = 1e-5 runs).
POINTS_1E4="0.75:0.0 0.82:0.0 0.86:0.0 0.90:0.0 0.75:2e-3 0.82:2e-3 0.86:2e-3 0.90:2e-3
0.75:2e-2 0.82:2e-2 0.86:2e-2 0.90:2e-2"
EXTRA_1E4="0.82:2e-4 0.75:2e-4 0.86:2e-4 0.90:2e-4"

list_1e4() {
    for pu in $1; do
        local phi=${pu%%:*} u=${pu##*:}
        # Strain and transient: 5 / 1.5 at the first point, 4 / 1.5 at the
        # next four, 3 / 1 at the others (the host's load set the budget).
        local strain=3.0 transient=1.0
        case $pu in
            0.75:0.0) strain=5.0 transient=1.5 ;;
            0.82:0.0 | 0.86:0.0 | 0.90:0.0 | 0.75:2e-3) strain=4.0 transient=1.5 ;;
        esac
        for seed in $SEEDS; do
            for dt in $DTS; do
                local d="$OUT/gd1e-4/phi${phi}_u${u}_s${seed}_dt${dt}"
                write_run "$d" 1e-4 "$phi" "$u" "$seed" "$dt" "$strain" "$transient" 6e-4 ""
                echo "$d"
            done
        done
    done
}

list_1e5() {
    for pu in $POINTS_1E4; do
        set -- ${pu%%:*} ${pu##*:}
        for seed in $SEEDS; do
            for dt in $DTS; do
                local d="$OUT/gd1e-5/phi${1}_u${2}_s${seed}_dt${dt}"
                write_run "$d" 1e-5 "$1" "$2" "$seed" "$dt" 0.6 0.2 6e-5 \
                    "$OUT/gd1e-4/phi${1}_u${2}_s${seed}_dt0.05/out"
                echo "$d"
            done
        done
    done
}

run_one() {
    local d=$1
    [ -f "$d/out/summary.json" ] && return 0
    # Several drivers may share the list: the first to lock a run does it
    # (remove the .lock folders of runs an interrupted study left unfinished).
    mkdir "$d/.lock" 2>/dev/null || return 0
    rm -rf "$d/out"
    nice -n 10 /usr/bin/time -v -o "$d/time.txt" "$BIN" run "$d/run.ron" --out "$d/out" --quiet \
        > "$d/log.txt" 2>&1 || echo "FAILED $d" >&2
}
export -f run_one
export BIN

if [ "$ONLY" = all ] || [ "$ONLY" = 1e-4 ]; then
    list_1e4 "$POINTS_1E4" | xargs -P "$JOBS" -I{} bash -c 'run_one "$@"' _ {}
fi
if [ "$ONLY" = all ] || [ "$ONLY" = 1e-5 ]; then
    list_1e5 | xargs -P "$JOBS" -I{} bash -c 'run_one "$@"' _ {}
fi
if [ "$ONLY" = all ] || [ "$ONLY" = 1e-4 ]; then
    list_1e4 "$EXTRA_1E4" | xargs -P "$JOBS" -I{} bash -c 'run_one "$@"' _ {}
fi
