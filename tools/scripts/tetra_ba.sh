#!/bin/sh
# B against A on Sierpinski tetrahedra of growing size, both terminations.
# Usage: tools/scripts/tetra_ba.sh OUTDIR   (run from the repository root after
# `cargo build --release -p bspc`). Every command is echoed before its output.
set -u
OUT=${1:-/tmp/tetra_ba}
mkdir -p "$OUT"
B=./target/release/bspc
run() { echo "\$ $*"; "$@"; echo; }
for n in 4 5 6 7 8 9 10; do
  size=256; [ "$n" -ge 9 ] && size=128
  for t in paper auto; do
    {
      date -u
      run $B stats spd:tetra:$n --termination $t --json
      run $B measure spd:tetra:$n --methods A,Ae,B --runs 3 --min-seconds 0.5 \
          --threads 1 --size $size --termination $t
    } > "$OUT/tetra$n-$t.txt" 2>&1
  done
done
