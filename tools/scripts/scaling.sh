#!/bin/sh
# Tree numbers and TTR ratios of every SPD generator against its size, with the
# paper's termination. Usage: tools/scripts/scaling.sh OUTDIR [stats|measure]
# (run from the repository root after `cargo build --release -p bspc`).
set -u
OUT=${1:-/tmp/scaling}; WHAT=${2:-stats}
mkdir -p "$OUT"
B=./target/release/bspc
SCENES="tetra:6 tetra:7 tetra:8 tetra:9 tetra:10 balls:3 balls:4 balls:5 balls:6
gears:2 gears:4 gears:8 gears:16 mount:4 mount:6 mount:8 mount:9
rings:5 rings:10 rings:20 rings:37 tree:8 tree:12 tree:16 tree:18"
for s in $SCENES; do
  f="$OUT/$(echo $s | tr : -)-$WHAT.txt"
  {
    date -u
    if [ "$WHAT" = stats ]; then
      echo "\$ /usr/bin/time -v $B stats spd:$s --termination paper --json --threads 1"
      /usr/bin/time -v $B stats spd:$s --termination paper --json --threads 1
    else
      size=128; runs=3
      echo "\$ $B measure spd:$s --methods A,B,C --runs $runs --min-seconds 0.3 --size $size --threads 1"
      timeout 300 $B measure spd:$s --methods A,B,C --runs $runs --min-seconds 0.3 --size $size --threads 1
    fi
  } > "$f" 2>&1
done
