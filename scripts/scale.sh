#!/usr/bin/env bash
# Throughput against swarm size: runs configs/scale{6,16,32,64}.toml
# (lockstep, FIFO, 100 x 100 grid, random geometric links, moving robots)
# and prints steps per second (steps / the run's wall time in
# summary.json, which counts the start-up handshake too) and CPU per
# agent per step (user + sys of swarm and all its agents from
# /usr/bin/time, divided by agents x steps; the orchestrator's share is
# included).
#
#   scripts/scale.sh [STEPS] [SIZES...]
set -euo pipefail

cd "$(dirname "$0")/.."
steps=${1:-30}
shift || true
sizes=("$@")
[[ ${#sizes[@]} -gt 0 ]] || sizes=(6 16 32 64)

cargo build --release --workspace --quiet
mkdir -p runs/scale
printf '%6s %6s %10s %10s %12s %12s %18s\n' agents steps wall_s steps_per_s user_s sys_s cpu_ms_agent_step
for n in "${sizes[@]}"; do
    out=runs/scale/n$n
    rm -rf "$out"
    /usr/bin/time -f '%U %S' -o "$out.time" \
        target/release/swarm run "configs/scale$n.toml" --steps "$steps" --out "$out" >"$out.stdout" 2>"$out.stderr"
    read -r user sys <"$out.time"
    wall=$(grep -o '"wall_time_s": *[0-9.e+-]*' "$out/summary.json" | sed 's/.*: *//')
    done_steps=$(grep -o '"steps_completed": *[0-9]*' "$out/summary.json" | sed 's/.*: *//')
    awk -v n="$n" -v k="$done_steps" -v w="$wall" -v u="$user" -v s="$sys" 'BEGIN {
        printf "%6d %6d %10.2f %10.2f %12.2f %12.2f %18.2f\n", n, k, w, k / w, u, s, 1000 * (u + s) / (n * k)
    }'
done
