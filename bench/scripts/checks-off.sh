#!/usr/bin/env bash
# What the checkers (`--check races`, `--check bounds`) cost when they are
# off: the shipped compute kernels timed with two builds of `wgsim`, one
# without the checker code (BEFORE, e.g. built from the commit before it
# landed) and one with it (AFTER), in alternating rounds of the same run,
# and with the checks on (AFTER only). Prints the median dispatch time of
# each (the `elapsed_ms` of `--json`, so compiling and printing are left
# out) and the ratios.
#
#   bench/scripts/checks-off.sh BEFORE/wgsim AFTER/wgsim [ROUNDS]
set -euo pipefail
before=$1
after=$2
rounds=${3:-11}
root=$(cd "$(dirname "$0")/../.." && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
printf '\x00\x00\x00\x40' > "$tmp/a.bin" # a = 2.0

kernels=(
  "blinn_phong --dispatch 64,64 --buffer 0:0:1048576"
  "mandelbrot --dispatch 32,32 --buffer 0:0:262144"
  "prefix_sum --dispatch 512 --buffer 0:0:524288 --buffer 0:1:524288 --buffer 0:2:2048"
  "histogram --dispatch 64 --buffer 0:0:524288 --buffer 0:1:1024"
  "saxpy --dispatch 4096 --buffer 0:0:4194304 --buffer 0:1:4194304 --uniform 0:2=$tmp/a.bin"
)

elapsed() { # binary, kernel args...
  local bin=$1 name=$2
  shift 2
  "$bin" compute "$root/shaders/compute/$name.wgsl" "$@" --json \
    | grep -o '"elapsed_ms":[0-9.e+-]*' | cut -d: -f2
}

median() { sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }

printf '%-12s %12s %12s %8s %12s %8s %12s %8s\n' kernel before_ms after_ms ratio races_ms ratio bounds_ms ratio
for k in "${kernels[@]}"; do
  read -r name args <<< "$k"
  # shellcheck disable=SC2086
  for ((r = 0; r < rounds; r++)); do
    elapsed "$before" "$name" $args >> "$tmp/$name.before"
    elapsed "$after" "$name" $args >> "$tmp/$name.after"
    elapsed "$after" "$name" $args --check races >> "$tmp/$name.races"
    elapsed "$after" "$name" $args --check bounds >> "$tmp/$name.bounds"
  done
  b=$(median < "$tmp/$name.before")
  a=$(median < "$tmp/$name.after")
  ra=$(median < "$tmp/$name.races")
  bo=$(median < "$tmp/$name.bounds")
  awk -v n="$name" -v b="$b" -v a="$a" -v r="$ra" -v o="$bo" \
    'BEGIN { printf "%-12s %12.2f %12.2f %8.3f %12.2f %8.2f %12.2f %8.2f\n", n, b, a, a / b, r, r / a, o, o / a }'
done
