#!/usr/bin/env bash
# `bspc bench` of a generic x86-64 build against a `-C target-cpu=native` build of
# the same checkout, the two binaries run in alternation (generic, native, generic,
# native, ...) so that a machine's drift falls on both alike.
#
# How each side is set up:
# - generic: `cargo build --release -p bspc --features embree` with no RUSTFLAGS,
#   into target/generic: the x86-64 baseline (SSE2) for all Rust code; our packet
#   traversals still pick their AVX2 clones at run time (`multiversion`), glam and
#   obvhs do not.
# - native: the same command with RUSTFLAGS="-C target-cpu=native", into
#   target/native: every crate built from source (ours, obvhs, glam, and what
#   they instantiate of the standard library) compiled for this machine's CPU,
#   so the AVX2 clones are chosen at compile time.
# - Embree: the same system library (Debian's libembree-dev) in both; it picks its
#   code for the CPU at run time either way.
#
# Usage (from anywhere in the repository):
#   tools/scripts/bench_native.sh OUTDIR SCENE...
# Environment: ROUNDS (alternations, default 3), REPS (`--reps`, default 3),
# BENCH_ARGS (more `bspc bench` options, e.g. "--size 256 --rays 50000"),
# BASELINE (`--baseline`, default embree).
# Each run's JSON lines go to OUTDIR/{generic,native}-ROUND.jsonl; the table of
# tools/scripts/bench_native_report.py is printed at the end and kept in
# OUTDIR/report.txt.
set -euo pipefail
if [ $# -lt 2 ]; then
    echo "usage: $0 OUTDIR SCENE..." >&2
    exit 2
fi
OUT=$1
shift
ROUNDS=${ROUNDS:-3}
REPS=${REPS:-3}
BASELINE=${BASELINE:-embree}
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
mkdir -p "$OUT"

cd "$ROOT"
env -u RUSTFLAGS -u CARGO_ENCODED_RUSTFLAGS CARGO_TARGET_DIR=target/generic \
    cargo build --release -p bspc --features embree --quiet
env -u CARGO_ENCODED_RUSTFLAGS RUSTFLAGS="-C target-cpu=native" CARGO_TARGET_DIR=target/native \
    cargo build --release -p bspc --features embree --quiet

{
    echo "commit $(git rev-parse --short HEAD)$(git diff --quiet HEAD || echo ' (with uncommitted changes)')"
    echo "cpu $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ //')"
    echo "rounds $ROUNDS, bspc bench $* --baseline $BASELINE --threads 1 --reps $REPS ${BENCH_ARGS:-}"
} > "$OUT/setup.txt"
cat "$OUT/setup.txt"

for round in $(seq 1 "$ROUNDS"); do
    for build in generic native; do
        echo "round $round: $build" >&2
        # shellcheck disable=SC2086 # BENCH_ARGS is a list of options
        "target/$build/release/bspc" bench "$@" --baseline "$BASELINE" --threads 1 \
            --reps "$REPS" ${BENCH_ARGS:-} --json > "$OUT/$build-$round.jsonl"
    done
done

python3 "$ROOT/tools/scripts/bench_native_report.py" "$OUT" | tee "$OUT/report.txt"
