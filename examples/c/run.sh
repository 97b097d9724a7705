#!/usr/bin/env bash
# Builds the C API's static library and examples/c/trace_camera.c against it,
# traces a scene's camera rays with it and with the Rust API, and fails unless
# the two checksum lines agree.
set -euo pipefail
cd "$(dirname "$0")/../.."

out="${TMPDIR:-/tmp}/ropebsp-c-example.$$"
mkdir -p "$out"
trap 'rm -rf "$out"' EXIT

cargo build --release -p ropebsp-capi --quiet
cc -O2 -std=c11 -Wall -Wextra -Werror -I capi/include examples/c/trace_camera.c \
    target/release/libropebsp_c.a -lpthread -ldl -lm -o "$out/trace_camera"
# The header is C++ too.
if command -v c++ >/dev/null 2>&1; then
    echo '#include "ropebsp.h"' | c++ -std=c++11 -Wall -Wextra -Werror -I capi/include -x c++ -fsyntax-only -
fi

cargo run --release -p bspc --quiet -- build spd:tetra:5 -o "$out/tetra.bsp" --quiet >/dev/null
c_line="$("$out/trace_camera" "$out/tetra.bsp" 64)"
rust_line="$(cargo run --release -p ropebsp-capi --quiet --example trace_camera -- "$out/tetra.bsp" 64)"
echo "C:    $c_line"
echo "Rust: $rust_line"
if [ "$c_line" != "$rust_line" ]; then
    echo "examples/c/run.sh: the C and the Rust checksums differ" >&2
    exit 1
fi
