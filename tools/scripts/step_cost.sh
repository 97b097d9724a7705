#!/usr/bin/env bash
# The cost of a traversal step: instructions, conditional branches, mispredicted
# branches, D1 and LL misses of the stack traversal (B), rope trees (C), our
# 3D-DDA (G) and the textbook 3D-DDA over G's grid, from callgrind's simulation,
# collected in `trace_all` of examples/step_cost.rs alone (the build excluded).
# Prints the table of docs/table2.md ("Per traversal step").
#
# usage: tools/scripts/step_cost.sh [OUT_DIR]   (default target/step_cost)
#   SCENES="balls mount rings"  SPD scenes of ../shared/spd (or $ROPEBSP_SHARED/spd),
#                               at the paper's sizes; G at the paper's resolution
#   SIZE=128                    (SIZE + 1)² eye rays
#   KINDS="eye reflection"      the eye rays, and the reflections of their hits
# Simulated caches: I1 and D1 32 KiB 8-way, LL 512 KiB 8-way (the host's L2),
# 64-byte lines. Not for CI: each run takes up to a minute or two.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-target/step_cost}
size=${SIZE:-128}
scenes=${SCENES:-balls mount rings}
kinds=${KINDS:-eye reflection}
spd=${ROPEBSP_SHARED:-../shared}/spd
mkdir -p "$out"
cargo build --release --example step_cost
bin=${CARGO_TARGET_DIR:-target}/release/examples/step_cost
runs=()
for k in $kinds; do
    for s in $scenes; do
        for m in B C G dda; do
            base=$out/$s.$k.$m
            echo "$s $k $m" >&2
            valgrind --tool=callgrind --collect-atstart=no --toggle-collect='step_cost::trace_all' \
                --branch-sim=yes --cache-sim=yes --I1=32768,8,64 --D1=32768,8,64 --LL=524288,8,64 \
                --dump-instr=yes --callgrind-out-file="$base.callgrind" \
                "$bin" "$spd/$s.nff" "$m" "$size" "$k" >"$base.txt" 2>"$base.log"
            runs+=("$s $k, $m=$base.callgrind:$base.txt")
        done
    done
done
python3 tools/scripts/step_cost.py "$bin" "${runs[@]}"
