#!/usr/bin/env bash
# CPU time of the current tree against a baseline commit, case by case.
#
#   scripts/bench-compare.sh --baseline <commit|binary> [--repeat N] [--cases a,b,...] [--out FILE.csv]
#
# A baseline that is an executable file is used as it is (an `mps-validate` built elsewhere).
# Otherwise it names a commit: the script builds the baseline's `mps-validate` (release) in a scratch worktree
# ${TMPDIR:-/tmp}/mps-bench-<hash> with its own target directory (reused when it is already
# built) and the current working tree's (its CARGO_TARGET_DIR, default ./target). Runs every
# case N times per side (default 3) with one thread (RAYON_NUM_THREADS=1), interleaved
# b, c, b, c, ... so that a drift of the machine's speed hits both sides alike, and takes the
# CPU time (user + sys) of each run. Prints a markdown table (medians, CPU-s per simulated
# second, ratio baseline/current: above 1 means the current tree is faster) and writes it to
# a CSV (default reports/performance/bench-compare.csv).
#
# Cases (default: all four; about 8 min with --repeat 3 on a 2-core machine):
#   still-water     the built-in still-water tank, paper resolution, 0.5 s
#   dambreak        mps-validate/bench/dambreak-mpsbasic.toml (MPS-Basic's 2-D dam break), 0.3 s
#   solitary-wall   one member of the solitary-wall sweep (H/h = 0.40: the shipped file without
#                   its [[sweep]] members, whose base document is that member), 1.5 s
#   landslide       the built-in landslide, its shipped end time 1.5 s
# Both sides run the same case files (the current tree's); the built-in cases are each
# binary's own.
set -euo pipefail

usage() {
    sed -n '2,4p' "$0" | sed 's/^# \{0,1\}//' >&2
    exit 2
}

baseline=""
repeat=3
cases="still-water,dambreak,solitary-wall,landslide"
out=""
while [ $# -gt 0 ]; do
    case "$1" in
        --baseline) baseline="${2:?--baseline needs a commit}"; shift 2 ;;
        --repeat) repeat="${2:?--repeat needs a number}"; shift 2 ;;
        --cases) cases="${2:?--cases needs a list}"; shift 2 ;;
        --out) out="${2:?--out needs a file}"; shift 2 ;;
        -h|--help) usage ;;
        *) echo "bench-compare: unknown argument '$1'" >&2; usage ;;
    esac
done
[ -n "$baseline" ] || usage
case "$repeat" in ''|*[!0-9]*|0) echo "bench-compare: --repeat expects a positive integer" >&2; exit 2 ;; esac

root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
out=${out:-$root/reports/performance/bench-compare.csv}
baseline_bin=""
if [ -f "$baseline" ] && [ -x "$baseline" ]; then
    baseline_bin=$(cd "$(dirname "$baseline")" && pwd)/$(basename "$baseline")
    short=$(basename "$baseline")
else
    hash=$(git rev-parse --verify --quiet "${baseline}^{commit}") || {
        echo "bench-compare: '$baseline' is neither an executable file nor a commit" >&2
        exit 2
    }
    short=${hash:0:10}
    scratch=${TMPDIR:-/tmp}/mps-bench-$short
fi

IFS=, read -r -a case_list <<<"$cases"
for c in "${case_list[@]}"; do
    case "$c" in
        still-water|dambreak|solitary-wall|landslide) ;;
        *)
            echo "bench-compare: unknown case '$c' (still-water, dambreak, solitary-wall, landslide)" >&2
            exit 2
            ;;
    esac
done

work=$(mktemp -d "${TMPDIR:-/tmp}/mps-bench-runs.XXXXXX")
# Case table: name -> arguments of `mps-validate run` (without --out); the last one is the
# end time.
sw_member=$work/solitary-wall-h040.toml
sed '/^# The sweep:/,$d; /^\[\[sweep\]\]/,$d' mps-cases/cases/solitary-wall.toml >"$sw_member"
case_args() {
    case "$1" in
        still-water) echo "still-water --end-time 0.5" ;;
        dambreak) echo "$root/mps-validate/bench/dambreak-mpsbasic.toml --end-time 0.3" ;;
        solitary-wall) echo "$sw_member --end-time 1.5" ;;
        landslide) echo "landslide --end-time 1.5" ;;
        *) return 1 ;;
    esac
}

# The baseline binary, in its own worktree and target directory (kept for the next call).
if [ -z "$baseline_bin" ]; then
    if [ ! -e "$scratch/.git" ]; then
        git worktree prune
        rm -rf "$scratch"
        git worktree add --detach "$scratch" "$hash" >/dev/null
    fi
    echo "== building the baseline $short in $scratch" >&2
    (cd "$scratch" && CARGO_TARGET_DIR="$scratch/target" cargo build --release -p mps-validate)
    baseline_bin=$scratch/target/release/mps-validate
fi
echo "== building the current tree" >&2
cargo build --release -p mps-validate
cur_target=${CARGO_TARGET_DIR:-$root/target}
# Copies, so that a rebuild during the benchmark cannot swap a binary between runs.
cp "$baseline_bin" "$work/mps-validate-baseline"
cp "$cur_target/release/mps-validate" "$work/mps-validate-current"

# CPU seconds (user + sys) of one run; its outputs go to $work/<case>/<side>-<k>.
TIMEFORMAT='%3U %3S'
run_once() { # side case k
    local bin=$work/mps-validate-$1 dir=$work/$2/$1-$3 t u s
    mkdir -p "$dir"
    # shellcheck disable=SC2046
    t=$({ time RAYON_NUM_THREADS=1 "$bin" run $(case_args "$2") --out "$dir" \
        >"$dir/stdout.log" 2>"$dir/stderr.log"; } 2>&1) || {
        echo "bench-compare: $1 run of $2 failed (see $dir/stderr.log)" >&2
        exit 1
    }
    read -r u s <<<"$t"
    awk -v u="$u" -v s="$s" 'BEGIN { printf "%.3f\n", u + s }'
}

# The value of run metric $2 (particles, steps, failed_at_s) in run directory $1.
metric() {
    awk -F, -v m="$2" 'NR > 1 && $5 == m { print $6; exit }' "$1/metrics.csv"
}
median() { tr ' ' '\n' | grep . | sort -g | awk '{ v[NR] = $1 } END {
    if (NR % 2) print v[(NR + 1) / 2]; else print (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }

mkdir -p "$(dirname "$out")"
echo "case,particles,steps,simulated_s,baseline_cpu_s,current_cpu_s,baseline_cpu_per_sim_s,current_cpu_per_sim_s,ratio_baseline_over_current,baseline_runs_cpu_s,current_runs_cpu_s" >"$work/table.csv"
for c in "${case_list[@]}"; do
    b_times="" c_times=""
    for k in $(seq 1 "$repeat"); do
        tb=$(run_once baseline "$c" "$k")
        tc=$(run_once current "$c" "$k")
        echo "   $c run $k: baseline $tb s, current $tc s" >&2
        b_times="$b_times $tb" c_times="$c_times $tc"
    done
    d=$work/$c/current-1 db=$work/$c/baseline-1
    particles=$(metric "$d" particles) steps=$(metric "$d" steps)
    # A difference between the two sides is shown as baseline/current.
    [ "$(metric "$db" particles)" = "$particles" ] || particles="$(metric "$db" particles)/$particles"
    [ "$(metric "$db" steps)" = "$steps" ] || steps="$(metric "$db" steps)/$steps"
    end=$(case_args "$c" | awk '{ print $NF }')
    sim=$(metric "$d" failed_at_s)
    sim=${sim:-$end}
    bm=$(echo "$b_times" | median) cm=$(echo "$c_times" | median)
    awk -v c="$c" -v p="$particles" -v s="$steps" -v t="$sim" -v b="$bm" -v m="$cm" \
        -v bl="$(echo $b_times | tr ' ' ';')" -v cl="$(echo $c_times | tr ' ' ';')" 'BEGIN {
        printf "%s,%s,%s,%s,%.2f,%.2f,%.2f,%.2f,%.3f,%s,%s\n", c, p, s, t, b, m, b / t, m / t,
            b / m, bl, cl }' >>"$work/table.csv"
done
cp "$work/table.csv" "$out"

echo
echo "Baseline $short against the current tree ($(git describe --always --dirty)), $repeat runs per side, one thread, CPU s = user + sys, medians:"
echo
echo "| case | particles | steps | simulated s | baseline CPU s | current CPU s | baseline CPU s / sim s | current CPU s / sim s | baseline / current |"
echo "|---|---:|---:|---:|---:|---:|---:|---:|---:|"
tail -n +2 "$out" | awk -F, '{ printf "| %s | %s | %s | %s | %s | %s | %s | %s | %s |\n", $1, $2, $3, $4, $5, $6, $7, $8, $9 }'
echo
echo "CSV (with every run's CPU s): $out; run outputs: $work"
