#!/usr/bin/env bash
# Whether the realtime clock holds its slots: runs configs/scale16.toml (or
# the config given) under `clock = "realtime"` at RATE steps per second and
# prints how many of its agent-slots missed their report (`report_missed`
# events) and how many reports came late. A slot is missed when an agent's
# report for a step has not arrived by the end of that step's slot.
#
#   scripts/realtime.sh [RATE] [STEPS] [CONFIG]
set -euo pipefail

cd "$(dirname "$0")/.."
rate=${1:-20}
steps=${2:-200}
config=${3:-configs/scale16.toml}

cargo build --release --workspace --quiet
out=runs/realtime
rm -rf "$out" "$out.toml"
mkdir -p "$(dirname "$out")"
sed -e 's/^clock = "lockstep"/clock = "realtime"/' -e "s/^step_timeout_ms = .*/rate = $rate/" "$config" >"$out.toml"
/usr/bin/time -f '%U %S' -o "$out.time" target/release/swarm run "$out.toml" --steps "$steps" --out "$out" >/dev/null
read -r user sys <"$out.time"
agents=$(grep -c '^\[\[robots\]\]' "$config")
missed=$(grep -c '"report_missed"' "$out/events.jsonl" || true)
late=$(grep -c '"late_report"' "$out/events.jsonl" || true)
printf 'rate %s Hz, %s agents, %s steps: %s of %s slots missed, %s late reports; CPU %.2f ms per agent-step\n' \
    "$rate" "$agents" "$steps" "$missed" "$((agents * steps))" "$late" \
    "$(awk -v u="$user" -v s="$sys" -v n="$agents" -v k="$steps" 'BEGIN { print 1000 * (u + s) / (n * k) }')"
