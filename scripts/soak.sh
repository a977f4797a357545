#!/usr/bin/env bash
# Soak run: 64 agents for thousands of steps under link churn
# (configs/soak64.toml). Samples VmRSS and VmHWM of every agent process
# every few seconds and prints, per sample, the step reached and the
# min/median/max RSS over the agents, then the first sample against the
# last. Memory is flat when the end's median and max RSS are close to the
# start's.
#
#   scripts/soak.sh [CONFIG] [OUT] [INTERVAL_S] [STEPS]
#
# STEPS (default: the config's) cuts the run short with `--steps`.
set -euo pipefail

cd "$(dirname "$0")/.."
config=${1:-configs/soak64.toml}
out=${2:-runs/soak}
interval=${3:-5}
steps_arg=()
[[ -n ${4:-} ]] && steps_arg=(--steps "$4")

cargo build --release --workspace --quiet
rm -rf "$out"
target/release/swarm run "$config" "${steps_arg[@]}" --out "$out" >"$out.stdout" 2>"$out.stderr" &
swarm=$!
samples=$(mktemp)
trap 'rm -f "$samples"' EXIT

# Step of the last complete estimates row (rows of a step are flushed together).
last_step() {
    [[ -f $out/estimates.csv ]] || { echo 0; return; }
    tail -n 2 "$out/estimates.csv" | head -n 1 | cut -d, -f1 | grep -E '^[0-9]+$' || echo 0
}

# "rss_kb hwm_kb" of every child of the swarm that is an agent.
agent_memory() {
    for pid in $(ps --ppid "$swarm" -o pid= 2>/dev/null); do
        awk '/^VmRSS:/ {r=$2} /^VmHWM:/ {h=$2} END {if (r) print r, h}' "/proc/$pid/status" 2>/dev/null || true
    done
}

start=$(date +%s)
printf '%8s %7s %7s %9s %9s %9s %9s\n' elapsed_s step agents min_rss_mb med_rss_mb max_rss_mb max_hwm_mb
while kill -0 "$swarm" 2>/dev/null; do
    mem=$(agent_memory)
    if [[ -n $mem ]]; then
        step=$(last_step)
        line=$(echo "$mem" | sort -n | awk -v t=$(( $(date +%s) - start )) -v step="$step" '
            { rss[NR] = $1; if ($2 > hwm) hwm = $2 }
            END {
                med = (NR % 2) ? rss[(NR + 1) / 2] : (rss[NR / 2] + rss[NR / 2 + 1]) / 2
                printf "%8d %7d %7d %9.1f %9.1f %9.1f %9.1f\n", t, step, NR, rss[1] / 1024, med / 1024, rss[NR] / 1024, hwm / 1024
            }')
        echo "$line"
        # Only samples with every agent up and a step done count for start/end.
        if [[ $step -gt 0 ]]; then echo "$line" >>"$samples"; fi
    fi
    sleep "$interval"
done
wait "$swarm" && status=0 || status=$?

echo
if [[ -s $samples ]]; then
    first=$(head -n 1 "$samples")
    last=$(tail -n 1 "$samples")
    printf '%6s %7s %9s %9s %9s %9s\n' "" step min_rss_mb med_rss_mb max_rss_mb max_hwm_mb
    echo "$first" | awk '{printf "%6s %7d %9.1f %9.1f %9.1f %9.1f\n", "start", $2, $4, $5, $6, $7}'
    echo "$last" | awk '{printf "%6s %7d %9.1f %9.1f %9.1f %9.1f\n", "end", $2, $4, $5, $6, $7}'
fi
echo "swarm exited with status $status after $(( $(date +%s) - start )) s; record in $out"
exit "$status"
