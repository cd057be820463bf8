#!/usr/bin/env bash
# The supplement's imposed-stress protocol for several sigma0 around the
# minimum of the flow curve, then its figure with the flow curve beside it:
#
#     examples/supplement/stress-sweep.sh [OUT] [FLOW_CURVE_CAMPAIGN]
#
# OUT defaults to runs/supplement-stress; the flow curve (a campaign folder
# of examples/supplement-flow-curve.ron) to campaigns/supplement-flow-curve.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
out="${1:-runs/supplement-stress}"
flow="${2:-campaigns/supplement-flow-curve}"
rheodisk="${RHEODISK:-cargo run --release --quiet --bin rheodisk --}"
mkdir -p "$out"
runs=()
for sigma0 in 5e-7 1.1e-6 1.593e-6 3e-6; do
    sed "s/Stress(1.593e-6)/Stress($sigma0)/" "$here/stress-control.ron" > "$out/stress-$sigma0.ron"
    $rheodisk run "$out/stress-$sigma0.ron" --out "$out/stress-$sigma0" --quiet
    runs+=("$out/stress-$sigma0")
done
args=(figures --stress "${runs[@]}" --out "$out/figures")
if [ -d "$flow" ] || [ -f "$flow" ]; then args+=(--flow-curve "$flow"); fi
$rheodisk "${args[@]}"
