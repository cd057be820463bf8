#!/usr/bin/env bash
# Side-by-side cost of LAMMPS and rheodisk on the same model, state point and
# number of steps, one after the other on this machine.
#
#   benches/compare-lammps.sh [--n N] [--phi PHI] [--u U] [--gammadot G]
#                             [--dt DT] [--lammps-dt DT] [--steps S] [--threads T]
#                             [--scheme implicit|split|verlet]
#
# LAMMPS (serial `lmp`, Debian's package `lammps`) runs the input in
# ../shared/bench/lammps (override with LAMMPS_BENCH_INPUTS) through its
# driver.py, which times `steps` steps after `steps/4` untimed ones. rheodisk
# runs `rheodisk bench` with the same N, phi, u, gammadot, dt and steps after
# the same warm-up. Prints both costs in ns per atom-step and their ratio.
# --lammps-dt runs LAMMPS at its own timestep (default: --dt), for the cost at
# equal accuracy: LAMMPS's damping from half-step velocities needs dt = 0.025
# for a 2 % energy balance, rheodisk's implicit damping holds it at 0.2
# (docs/performance.md); the script then also prints the cost per unit strain,
# ns per atom-step / (gammadot dt), and its ratio.
# Never part of CI: install LAMMPS by hand where you benchmark.
set -euo pipefail

n=10000 phi=0.82 u=2e-4 gammadot=1e-4 dt=0.1 lammps_dt= steps=4000 threads=1 scheme=implicit
while [[ $# -gt 0 ]]; do
  case "$1" in
    --n) n=$2 ;;
    --phi) phi=$2 ;;
    --u) u=$2 ;;
    --gammadot) gammadot=$2 ;;
    --dt) dt=$2 ;;
    --lammps-dt) lammps_dt=$2 ;;
    --steps) steps=$2 ;;
    --threads) threads=$2 ;;
    --scheme) scheme=$2 ;;
    *) echo "compare-lammps.sh: unknown option '$1' (allowed: --n --phi --u --gammadot --dt --lammps-dt --steps --threads --scheme)" >&2; exit 2 ;;
  esac
  shift 2
done

root=$(cd "$(dirname "$0")/.." && pwd)
inputs=${LAMMPS_BENCH_INPUTS:-$root/../shared/bench/lammps}
if ! command -v lmp > /dev/null; then
  echo "compare-lammps.sh: no 'lmp' on PATH; install Debian's package: apt-get install -y lammps" >&2
  exit 1
fi
if [[ ! -f $inputs/driver.py ]]; then
  echo "compare-lammps.sh: no driver.py in '$inputs' (set LAMMPS_BENCH_INPUTS)" >&2
  exit 1
fi
warmup=$((steps / 4))
lammps_dt=${lammps_dt:-$dt}
export LAMMPS_BENCH_DIR=${LAMMPS_BENCH_DIR:-$root/target/lammps-bench}

echo "== LAMMPS: N=$n phi=$phi u=$u gammadot=$gammadot dt=$lammps_dt steps=$steps (after $warmup untimed), serial"
lammps_json=$(python3 "$inputs/driver.py" perf --N "$n" --phi "$phi" --u "$u" --gdot "$gammadot" \
  --dt "$lammps_dt" --seed 1 --steps "$steps" --nequil "$warmup")
lammps_ns=$(python3 -c 'import json,sys; print("%.1f" % json.loads(sys.argv[1])["ns_per_atom_step"])' "$lammps_json")
echo "$lammps_json"

echo "== rheodisk: same state point, threads=$threads, scheme=$scheme"
cargo build --release --quiet -p rheodisk-cli --bin rheodisk --manifest-path "$root/Cargo.toml"
rheodisk_line=$("$root/target/release/rheodisk" bench --n "$n" --phi "$phi" --u "$u" \
  --gammadot "$gammadot" --dt "$dt" --steps "$steps" --warmup "$warmup" --threads "$threads" \
  --scheme "$scheme")
echo "$rheodisk_line"
rheodisk_ns=$(sed -E 's/.*: ([0-9.]+) ns\/atom-step.*/\1/' <<< "$rheodisk_line")

python3 - "$lammps_ns" "$rheodisk_ns" "$lammps_dt" "$dt" "$gammadot" <<'EOF'
import sys
lammps, ours, lammps_dt, dt, rate = map(float, sys.argv[1:])
print(f"== LAMMPS {lammps:.1f} ns/atom-step, rheodisk {ours:.1f} ns/atom-step: rheodisk is {lammps / ours:.1f}x faster")
if lammps_dt != dt:
    ls, rs = lammps / (rate * lammps_dt), ours / (rate * dt)
    print(f"== per unit strain: LAMMPS (dt {lammps_dt:g}) {ls:.3g} ns/atom, rheodisk (dt {dt:g}) {rs:.3g} ns/atom: rheodisk is {ls / rs:.1f}x faster")
EOF
