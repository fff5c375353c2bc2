#!/usr/bin/env bash
# Nightly validation report: the default matrix plus resolution x2 of every run and x4 of
# closure none (still water, solitary-wall sweep, landslide), with the convergence table
# (observed order of every metric). Runs in a persistent work directory, so runs whose key
# (parameters + executable) is unchanged since the last night are reused, and keeps a dated
# copy of the rendered report in reports/nightly/<YYYY-MM-DD>/ (reports/nightly/latest points
# at the newest). Exits non-zero when a metric violates mps-validate/tolerances.toml, after
# the copy is kept.
#
#   scripts/nightly.sh [extra `report` options, e.g. --jobs 2]
#
# On a cluster, run the shards with the scheduler instead (docs/cluster.md).
set -euo pipefail
cd "$(dirname "$0")/.."

day=$(date -u +%Y-%m-%d)
work=reports/nightly/work
out=reports/nightly/$day

cargo build --release -p mps-validate
bin=./target/release/mps-validate

"$bin" report --nightly --out "$work" "$@"

mkdir -p "$out"
cp "$work"/metrics.csv "$work"/index.md "$work"/index.html "$work"/manifest.toml "$out"/
cp "$work"/*.svg "$out"/ 2>/dev/null || true
ln -sfn "$day" reports/nightly/latest
echo "nightly report kept in $out"

status=0
"$bin" check --metrics "$out/metrics.csv" || status=1

# The verification tier: only the ignored tests, every one of them.
cargo test --workspace --release -- --ignored || status=1
exit $status
