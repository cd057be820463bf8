#!/usr/bin/env bash
# Builds the fuzz targets with libFuzzer on the stable toolchain and fuzzes
# one or all of them: `fuzz/run.sh [TARGET] [SECONDS]` (default: every
# target, 300 s each). New inputs that widen coverage go to
# fuzz/corpus/TARGET; a crash is written to fuzz/crashes/TARGET/. One
# process, one core. README.md beside this file says more.
set -euo pipefail
cd "$(dirname "$0")"
targets=(run_file campaign checkpoint fit_csv fit_json table gsd xyz lammps_data)
if [ $# -ge 1 ] && [ "$1" != all ]; then
    targets=("$1")
fi
seconds=${2:-300}
triple=$(rustc -vV | sed -n 's/^host: //p')
# Coverage instrumentation for libFuzzer (what `cargo fuzz` passes, without
# a sanitizer, so no nightly is needed). `--target` keeps these flags off
# build scripts and proc macros.
export RUSTFLAGS="--cfg fuzzing -Cpasses=sancov-module \
-Cllvm-args=-sanitizer-coverage-level=4 \
-Cllvm-args=-sanitizer-coverage-inline-8bit-counters \
-Cllvm-args=-sanitizer-coverage-pc-table \
-Cllvm-args=-sanitizer-coverage-trace-compares"
target_dir=${CARGO_TARGET_DIR:-target}
cargo build --release --locked --target "$triple" --bins
for t in "${targets[@]}"; do
    mkdir -p "corpus/$t" "crashes/$t"
    echo "== fuzzing $t for $seconds s"
    "$target_dir/$triple/release/$t" "corpus/$t" \
        -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
        -artifact_prefix="crashes/$t/" -print_final_stats=1 -close_fd_mask=3 ||
        echo "== $t: a crash, written to crashes/$t/"
done
