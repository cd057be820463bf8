#!/usr/bin/env bash
# The cluster path on a real scheduler: a one-node Slurm cluster on this
# machine (munged, slurmctld, slurmd; .ci/slurm/slurm.conf.in), a tiny
# campaign prepared by `rheodisk sweep --prepare-only` and submitted with
# `row submit` as real Slurm jobs, and its table compared with the one
# `rheodisk sweep` makes of the same campaign here. docs/cluster.md
# describes it.
#
# Needs root and apt-get (Debian's slurm-wlm and munge). Without them it
# says so and exits 0; with them every failure is fatal.
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$PWD
start=$(date +%s)
say() { echo "slurm-roundtrip: $*"; }

if [ "$(id -u)" != 0 ] || ! command -v apt-get > /dev/null; then
    say "SKIPPED: needs root and apt-get to install slurm-wlm and munge"
    exit 0
fi
if ! command -v slurmctld > /dev/null || ! command -v munged > /dev/null; then
    say "installing slurm-wlm and munge"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
        slurm-wlm munge > /dev/null
fi

# The program and row.
cargo build --quiet -p rheodisk-cli
target_dir=$(cargo metadata --format-version 1 --no-deps |
    python3 -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')
bin_dir=$target_dir/debug
row=$(command -v row || true)
if [ -z "$row" ]; then
    # Where the campaign CLI test installs it (cargo test runs before this).
    row=$target_dir/tools/bin/row
    if [ ! -x "$row" ]; then
        say "installing row 1.1.0"
        cargo install --quiet row --version 1.1.0 --locked --root "$target_dir/tools"
    fi
fi
say "$("$row" --version), $("$bin_dir/rheodisk" --version)"

work=$(mktemp -d /tmp/rheodisk-slurm.XXXXXX)
state=$work/state
mkdir -p "$state/ctld" "$state/d"

# One node: this machine as it is.
host=$(hostname -s)
cpus=$(nproc)
memory=$(awk '/^MemTotal:/ { print int($2 / 1024 * 0.9) }' /proc/meminfo)
conf=$work/slurm.conf
sed -e "s|@HOST@|$host|g" -e "s|@CPUS@|$cpus|g" -e "s|@MEMORY@|$memory|g" \
    -e "s|@STATE@|$state|g" .ci/slurm/slurm.conf.in > "$conf"
export SLURM_CONF=$conf

stop_daemons() {
    local pids=()
    for pidfile in "$state/slurmd.pid" "$state/slurmctld.pid" "$work/munged.pid"; do
        if [ -f "$pidfile" ]; then
            pids+=("$(cat "$pidfile")")
            kill "${pids[-1]}" 2> /dev/null || true
        fi
    done
    # Wait (up to 10 s) until they have exited and stopped writing state.
    for _ in $(seq 50); do
        local alive=0
        for pid in "${pids[@]}"; do
            if kill -0 "$pid" 2> /dev/null; then alive=1; fi
        done
        [ "$alive" = 0 ] && break
        sleep 0.2
    done
}
on_exit() {
    local rc=$?
    if [ "$rc" != 0 ]; then
        say "FAILED (exit $rc); the daemons' logs:"
        tail -n 30 "$state"/*.log "$work"/munged.log 2> /dev/null || true
    fi
    stop_daemons
    if [ "$rc" = 0 ]; then
        # The scratch folder only; a file a daemon still holds is no failure.
        rm -rf "$work" 2> /dev/null || true
    fi
    exit "$rc"
}
trap on_exit EXIT

# munged with its own socket and key copy, so that a munged already running
# on the machine is left alone.
munge_dir=$work/munge
mkdir -p "$munge_dir"
if [ ! -s /etc/munge/munge.key ]; then
    mungekey --create --keyfile /etc/munge/munge.key 2> /dev/null ||
        dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
fi
install -m 0400 /etc/munge/munge.key "$munge_dir/munge.key"
chmod 0755 "$munge_dir"
socket=$munge_dir/munge.socket.2
/usr/sbin/munged --force --key-file "$munge_dir/munge.key" --socket "$socket" \
    --pid-file "$work/munged.pid" --log-file "$work/munged.log" \
    --seed-file "$munge_dir/munge.seed"
# Slurm's munge plugins (auth and job credentials) find the socket through
# AuthInfo.
sed -i "s|^AuthType=auth/munge|AuthType=auth/munge\nAuthInfo=socket=$socket|" "$conf"

/usr/sbin/slurmctld -f "$conf"
/usr/sbin/slurmd -f "$conf"
for _ in $(seq 60); do
    if sinfo -h -o '%T' 2> /dev/null | grep -qE '^(idle|mixed)'; then
        break
    fi
    sleep 0.5
done
sinfo -h -o '%T' | grep -qE '^(idle|mixed)' || {
    say "the node never came up"
    sinfo || true
    exit 1
}
say "cluster up: $(sinfo -h -o '%P %D %c %m %T') after $(($(date +%s) - start)) s"

# The tiny campaign: 2 chains of 2 rates, N = 100, short strain.
campaign=$work/slurm-ci.ron
cat > "$campaign" << 'EOF'
(
    name: "slurm-ci",
    description: "Slurm round trip of the CI",
    base: (
        relax: Some((force_tolerance: 1e-4, max_steps: 5000, dt: 0.05)),
        run: (sample_every: 0.02, blocks: 8, checkpoint_every: 0.1),
    ),
    grids: [
        (phi: [0.82], u: [0.0, 2e-3], gammadot: [1e-2, 5e-3], n: [100], seeds: [3]),
    ],
    strain: [
        (min_rate: 0.0, strain: 1.0, transient: 0.5, chained_transient: 0.25),
    ],
    jobs: 2,
)
EOF
export PATH=$bin_dir:$PATH
rheodisk sweep "$campaign" --out "$work/local" --quiet > /dev/null
rheodisk sweep "$campaign" --out "$work/slurm" --prepare-only > /dev/null

# row sees this cluster through its clusters.toml in $HOME/.config/row.
export HOME=$work/home
mkdir -p "$HOME/.config/row"
cp .ci/slurm/clusters.toml "$HOME/.config/row/clusters.toml"
export ROW_NO_PROGRESS=true ROW_COLOR=never
cd "$work/slurm"
"$row" show cluster | grep -q rheodisk-ci
"$row" submit --yes > "$work/submit.log" 2>&1 || {
    cat "$work/submit.log"
    exit 1
}
jobs=$(sed -n 's/.*[Ss]ubmitted job \([0-9][0-9]*\).*/\1/p' "$work/submit.log")
if [ "$(echo "$jobs" | grep -c .)" != 2 ]; then
    say "expected 2 Slurm jobs (one a chain), row said:"
    cat "$work/submit.log"
    exit 1
fi
say "row submitted Slurm jobs $(echo $jobs)"

# Wait for the jobs (a few seconds each), at most 2 minutes.
deadline=$(($(date +%s) + 120))
while [ -n "$(squeue -h -j "$(echo $jobs | tr ' ' ,)" -o '%i' 2> /dev/null)" ]; do
    if [ "$(date +%s)" -gt "$deadline" ]; then
        say "the jobs did not finish in 2 minutes"
        squeue
        exit 1
    fi
    sleep 1
done
for j in $jobs; do
    info=$(scontrol show job "$j")
    echo "$info" | grep -q 'JobState=COMPLETED' && echo "$info" | grep -q 'ExitCode=0:0' || {
        say "job $j did not complete:"
        echo "$info"
        cat slurm-"$j".out 2> /dev/null || true
        exit 1
    }
    # What Slurm granted is what workflow.toml asks for: one process, and
    # the walltime a directory times the chain's 2 directories.
    walltime=$(sed -n 's/^walltime.per_directory = "\(.*\)"/\1/p' workflow.toml)
    asked=$(echo "$walltime" | awk -F: '{ m = 2 * ($1 * 60 + $2); printf "%02d:%02d:00", m / 60, m % 60 }')
    echo "$info" | grep -q "NumTasks=1 " || {
        say "job $j: workflow.toml asks for 1 process; Slurm has:"
        echo "$info" | grep -E 'NumTasks|NumCPUs'
        exit 1
    }
    echo "$info" | grep -q "TimeLimit=$asked " || {
        say "job $j: workflow.toml asks for $asked in all; Slurm has:"
        echo "$info" | grep -oE 'TimeLimit=[^ ]+'
        exit 1
    }
    say "job $j COMPLETED: $(echo "$info" | grep -oE 'TimeLimit=[^ ]+') ($walltime per directory in workflow.toml), $(echo "$info" | grep -oE 'NumTasks=[^ ]+')"
done
"$row" show status

# The same table as the local sweep (wall times aside).
python3 - "$work/local/table.csv" "$work/slurm/table.csv" << 'EOF'
import csv, sys

def rows(path):
    with open(path, newline="") as f:
        out = [{k: v for k, v in r.items() if k != "wall_seconds"} for r in csv.DictReader(f)]
    return sorted(out, key=lambda r: r["id"])

local, slurm = rows(sys.argv[1]), rows(sys.argv[2])
assert len(local) == 4, f"the local sweep has {len(local)} rows, not 4"
assert local == slurm, f"tables differ:\nlocal {local}\nslurm {slurm}"
print(f"slurm-roundtrip: the {len(slurm)} rows of table.csv equal the local sweep's")
EOF
say "passed in $(($(date +%s) - start)) s"
