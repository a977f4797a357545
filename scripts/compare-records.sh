#!/usr/bin/env bash
# Determinism check across two builds: runs every config with the swarm of
# BIN_A and of BIN_B (folders holding `swarm` and `agent`) and compares the
# two records file by file. Prints one line per config, `NAME: same`,
# `NAME: DIFFERENT: <files>` or `NAME: FAILED (...)`, each with the wall
# time of both runs, and exits 0 only when every config is `same`. With
# BIN_A = BIN_B it shows that one build is deterministic under these rules.
#
#   scripts/compare-records.sh [--keep-a DIR] BIN_A BIN_B OUT [CONFIG...]
#
# CONFIG defaults to every configs/*.toml. Records go to OUT/a/NAME (BIN_A)
# and OUT/b/NAME (BIN_B), and stay there; beside each, NAME.stdout,
# NAME.stderr and NAME.status (exit status, seconds, steps, build and
# config hashes). `--keep-a DIR` writes BIN_A's records to DIR instead of
# OUT/a and reuses a record already there when its run exited 0 with the
# same swarm and agent binaries (sha256), the same config file and the
# same steps: a kept "before" reference is then not run again.
#
# Lengths: configs named scale32*, scale64* or soak64* run `--steps 6`
# (64 agents make well under one step per second on two cores); the others
# run at their full length except those listed in capped_steps below, which
# took over 3 minutes at full length; a capped run says so on its line.
# At most two swarm runs at a time (two cores), and a 32- or 64-agent one
# alone. A run still going after COMPARE_TIMEOUT_S seconds (default 1200)
# gets SIGINT, then SIGKILL 120 s later (64 agents stopped during start-up
# took about 30 s to wind down), and its config reports FAILED with
# timeout's exit status 124 (137 when killed). After any failed or interrupted run, `swarm clean` removes the
# shared memory of dead runs (it leaves live runs alone).
#
# What is compared: the set of files of the two records (a file in one and
# not the other is a difference), logs/ excepted (agents' stderr: pids and
# wall times); every other file byte for byte, except these, compared after
# dropping what is volatile by nature (see VOLATILE in the Python below):
#   plans.csv     column `solve_us`: the planner's wall-clock solve time.
#   run.json      `swarm_id`: drawn from the wall clock and the pid;
#                 `agent_program`: the path of the agent binary run, i.e.
#                 of BIN_A or BIN_B; `agents[].pid`: OS process ids.
#   events.jsonl  `pid` of every event (agent_start, agent_exit): OS
#                 process ids. And the order within a run of consecutive
#                 agent_ready lines of one step (agents' start-up race:
#                 the order their Ready messages reach the clock), and of
#                 agent_exit lines of one step (the order the supervisor
#                 reaps the agents at the end): such a run is sorted by
#                 agent before comparing. Every other line keeps its place.
#   summary.json  `wall_time_s`: the run's wall time;
#                 `planning.agents[].solve_us_median`, `.solve_us_p99`:
#                 wall-clock solve times of the planners.
set -euo pipefail

usage() {
    sed -n '/^#   scripts/s/^#   //p' "$0" >&2
    exit 2
}

root=$(cd "$(dirname "$0")/.." && pwd)
keep_a=
while [[ $# -gt 0 ]]; do
    case $1 in
        --keep-a) [[ $# -ge 2 ]] || usage; keep_a=$2; shift 2 ;;
        --keep-a=*) keep_a=${1#--keep-a=}; shift ;;
        -h | --help) usage ;;
        --) shift; break ;;
        -*) echo "compare-records: unknown option $1" >&2; usage ;;
        *) break ;;
    esac
done
[[ $# -ge 3 ]] || usage
bin_a=$(realpath -m "$1")
bin_b=$(realpath -m "$2")
out=$(realpath -m "$3")
shift 3
configs=("$@")
if [[ ${#configs[@]} -eq 0 ]]; then
    configs=("$root"/configs/*.toml)
fi
for bin in "$bin_a" "$bin_b"; do
    for exe in swarm agent; do
        [[ -x $bin/$exe ]] || { echo "compare-records: no executable $bin/$exe" >&2; exit 2; }
    done
done
declare -A seen=()
for i in "${!configs[@]}"; do
    [[ -f ${configs[$i]} ]] || { echo "compare-records: no config ${configs[$i]}" >&2; exit 2; }
    configs[$i]=$(realpath "${configs[$i]}")
    name=$(basename "${configs[$i]}" .toml)
    [[ -z ${seen[$name]:-} ]] || { echo "compare-records: two configs named $name" >&2; exit 2; }
    seen[$name]=1
done
rec_a=${keep_a:+$(realpath -m "$keep_a")}
rec_a=${rec_a:-$out/a}
rec_b=$out/b
mkdir -p "$rec_a" "$rec_b"
timeout_s=${COMPARE_TIMEOUT_S:-1200}

# Configs whose full length took over 3 minutes with the "before" build
# (measured on this 2-core machine, two runs at a time): name -> steps.
# None so far: of the full-length runs the slowest, scale16, took 15 s.
declare -A capped_steps=()

# The `--steps` for a config, empty for its full length.
steps_for() {
    case $1 in
        scale32* | scale64* | soak64*) echo 6 ;;
        *) echo "${capped_steps[$1]:-}" ;;
    esac
}

hashes() { # BIN CONFIG: what a kept record must have been made from.
    sha256sum "$1/swarm" "$1/agent" "$2" | awk '{printf "%s ", $1}'
}

# One run: BIN CONFIG RECORDS_DIR. Writes DIR/NAME and DIR/NAME.{stdout,stderr,status}.
run_one() {
    local bin=$1 config=$2 dir=$3
    local name steps t0 rc=0
    name=$(basename "$config" .toml)
    steps=$(steps_for "$name")
    rm -rf "${dir:?}/$name" "$dir/$name.status"
    t0=$(date +%s.%N)
    # SWARM_AGENT_BIN pins the agent to BIN/agent: without it the swarm
    # picks the `agent` beside it only when that file is not older than
    # itself, else runs itself as the agent.
    SWARM_AGENT_BIN=$bin/agent timeout -s INT -k 120 "$timeout_s" \
        "$bin/swarm" run "$config" ${steps:+--steps "$steps"} --out "$dir/$name" \
        </dev/null >"$dir/$name.stdout" 2>"$dir/$name.stderr" || rc=$?
    local secs
    secs=$(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')
    printf 'rc=%s\nsecs=%s\nsteps=%s\nhashes=%s\n' "$rc" "$secs" "$steps" "$(hashes "$bin" "$config")" \
        >"$dir/$name.status"
    echo "compare-records: $dir/$name: exit $rc in ${secs}s" >&2
}

field() { # STATUS_FILE KEY; empty when there is no such file
    sed -n "s/^$2=//p" "$1" 2>/dev/null || true
}

reusable() { # CONFIG: a kept record of BIN_A for CONFIG is up to date.
    local name status
    name=$(basename "$1" .toml)
    status=$rec_a/$name.status
    [[ -n $keep_a && -f $status && -d $rec_a/$name ]] &&
        [[ $(field "$status" rc) == 0 ]] &&
        [[ $(field "$status" steps) == "$(steps_for "$name")" ]] &&
        [[ $(field "$status" hashes) == "$(hashes "$bin_a" "$1")" ]]
}

# Shared memory that a killed swarm or agent left behind.
clean_shm() {
    "$bin_a/swarm" clean >&2 || true
}

stop() {
    trap - INT TERM
    echo "compare-records: interrupted, stopping the runs" >&2
    # SIGINT to each running job's `timeout`, which passes it to its swarm:
    # a swarm stopped that way removes its shared memory.
    for pid in $(jobs -rp); do
        pkill -INT -P "$pid" 2>/dev/null || true
    done
    wait || true
    clean_shm
    exit 130
}
trap stop INT TERM

# Waits until fewer than $1 runs are going.
slot() {
    while [[ $(jobs -rp | wc -l) -ge $1 ]]; do
        wait -n || true
    done
}
# A queue of (side, config) runs, two at a time, but a config of 32 or 64
# agents alone: two such swarms side by side are no faster on two cores,
# and the load makes agents miss the swarm's 3 s shutdown grace (see the
# hint below).
declare -A kept=()
for config in "${configs[@]}"; do
    case $(basename "$config") in
        scale32* | scale64* | soak64*) width=1 ;;
        *) width=2 ;;
    esac
    if reusable "$config"; then
        kept[$config]=1
        echo "compare-records: reusing $rec_a/$(basename "$config" .toml)" >&2
    else
        slot "$width"
        run_one "$bin_a" "$config" "$rec_a" &
    fi
    slot "$width"
    run_one "$bin_b" "$config" "$rec_b" &
    [[ $width == 2 ]] || slot 1
done
wait || true

# Compares two records; prints the differing files, nothing when same.
compare() {
    python3 - "$1" "$2" <<'PY'
import json, os, sys

a, b = sys.argv[1], sys.argv[2]

# Volatile by nature, so dropped before comparing (the reasons are in the
# header of this script). JSON paths: a key, or "*" for every list item.
VOLATILE = {
    "run.json": [("swarm_id",), ("agent_program",), ("agents", "*", "pid")],
    "summary.json": [
        ("wall_time_s",),
        ("planning", "agents", "*", "solve_us_median"),
        ("planning", "agents", "*", "solve_us_p99"),
    ],
    "events.jsonl": [("pid",)],  # per line
}
VOLATILE_COLUMNS = {"plans.csv": ["solve_us"]}
IGNORED_DIRS = {"logs"}
# events.jsonl: kinds whose consecutive lines of one step come in a racy
# order; compared sorted by agent.
RACY_ORDER_EVENTS = {"agent_ready", "agent_exit"}


def racy_runs_sorted(events):
    out, i = [], 0
    while i < len(events):
        e = events[i]
        j = i + 1
        if isinstance(e, dict) and e.get("event") in RACY_ORDER_EVENTS:
            key = (e.get("event"), e.get("step"))
            while j < len(events) and isinstance(events[j], dict) and (events[j].get("event"), events[j].get("step")) == key:
                j += 1
            out.extend(sorted(events[i:j], key=lambda v: json.dumps(v, sort_keys=True)))
        else:
            out.append(e)
        i = j
    return out


def files(root):
    found = set()
    for dirpath, dirnames, filenames in os.walk(root):
        rel = os.path.relpath(dirpath, root)
        if rel == ".":
            dirnames[:] = [d for d in dirnames if d not in IGNORED_DIRS]
            rel = ""
        for f in filenames:
            found.add(os.path.join(rel, f))
    return found


def drop(value, path):
    if not path:
        return
    head, rest = path[0], path[1:]
    if head == "*":
        items = value if isinstance(value, list) else []
    elif isinstance(value, dict) and head in value:
        if not rest:
            del value[head]
            return
        items = [value[head]]
    else:
        items = []
    for item in items:
        drop(item, rest)


def normalised(path, rel):
    with open(path, "rb") as f:
        data = f.read()
    try:
        if rel in VOLATILE and rel.endswith(".json"):
            value = json.loads(data)
            for p in VOLATILE[rel]:
                drop(value, p)
            return json.dumps(value).encode()
        if rel in VOLATILE and rel.endswith(".jsonl"):
            events = []
            for line in data.decode().splitlines():
                value = json.loads(line)
                for p in VOLATILE[rel]:
                    drop(value, p)
                events.append(value)
            return "\n".join(json.dumps(v) for v in racy_runs_sorted(events)).encode()
        if rel in VOLATILE_COLUMNS:
            lines = data.decode().split("\n")
            header = lines[0].split(",")
            skip = {i for i, c in enumerate(header) if c in VOLATILE_COLUMNS[rel]}
            return "\n".join(",".join(v for i, v in enumerate(l.split(",")) if i not in skip) for l in lines).encode()
    except (ValueError, UnicodeDecodeError):
        pass  # unparsable: compare the bytes
    return data


def killed_at_shutdown(root):
    """Agents SIGKILLed after the run's last step: the swarm gives agents
    3 s (SHUTDOWN_GRACE) to exit after it, a wall-clock bound that a loaded
    machine can miss; the record then lists them in agents_lost."""
    try:
        with open(os.path.join(root, "summary.json")) as f:
            summary = json.load(f)
        last = summary["steps_completed"]
        return [l["agent"] for l in summary["agents_lost"] if l.get("signal") == 9 and l.get("step") == last]
    except (OSError, ValueError, KeyError, TypeError):
        return []


fa, fb = files(a), files(b)
diff = [f"only-in-a:{f}" for f in sorted(fa - fb)] + [f"only-in-b:{f}" for f in sorted(fb - fa)]
for rel in sorted(fa & fb):
    if normalised(os.path.join(a, rel), rel) != normalised(os.path.join(b, rel), rel):
        diff.append(rel)
print(" ".join(diff))
if diff:
    hint = [f"{side}: agents {','.join(map(str, k))}" for side, k in (("a", killed_at_shutdown(a)), ("b", killed_at_shutdown(b))) if k]
    if hint:
        print("killed after the last step, past the swarm's 3 s shutdown grace (" + "; ".join(hint) + "): a timing flake, rerun this config")
PY
}

for dir in "$rec_a" "$rec_b"; do
    for config in "${configs[@]}"; do
        if [[ $(field "$dir/$(basename "$config" .toml).status" rc) != 0 ]]; then
            clean_shm
            break 2
        fi
    done
done

status=0
for config in "${configs[@]}"; do
    name=$(basename "$config" .toml)
    sa=$rec_a/$name.status
    sb=$rec_b/$name.status
    rc_a=$(field "$sa" rc)
    rc_b=$(field "$sb" rc)
    steps=$(steps_for "$name")
    note="a $(field "$sa" secs)s${kept[$config]:+ (kept)}, b $(field "$sb" secs)s"
    if [[ -n $steps ]]; then
        case $name in
            scale32* | scale64* | soak64*) note+=", --steps $steps" ;;
            *) note+=", capped at --steps $steps (over 3 min at full length)" ;;
        esac
    fi
    if [[ $rc_a != 0 || $rc_b != 0 ]]; then
        line="FAILED (a: exit ${rc_a:-?}, b: exit ${rc_b:-?}; see $rec_a/$name.stderr, $rec_b/$name.stderr)"
    else
        if text=$(compare "$rec_a/$name" "$rec_b/$name"); then
            mapfile -t verdict <<<"$text"
            if [[ -z ${verdict[0]:-} ]]; then
                line=same
            else
                line="DIFFERENT: ${verdict[0]}"
                [[ -z ${verdict[1]:-} ]] || note+="; ${verdict[1]}"
            fi
        else
            line="FAILED (the comparison itself failed, see its error above)"
        fi
    fi
    [[ $line == same ]] || status=1
    printf '%s: %s  (%s)\n' "$name" "$line" "$note"
done
exit "$status"
