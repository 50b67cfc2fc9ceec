#!/usr/bin/env bash
# check_layers.sh must be able to fail: it is run on small trees made here, one that
# keeps the layers, one where a lower layer includes a higher one, one with an
# equal-rank include and one with a folder that has no rank.
set -euo pipefail
check="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/check_layers.sh"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

make_tree() {  # make_tree DIR: core, geometry, io; io includes core and geometry
  mkdir -p "$1/core" "$1/geometry" "$1/io"
  printf '#pragma once\n' >"$1/core/error.hpp"
  printf '#pragma once\n#include "trj/core/error.hpp"\n' >"$1/geometry/mesh.hpp"
  printf '#include "trj/geometry/mesh.hpp"\n#include "trj/io/obj.hpp"\n' >"$1/io/obj.cpp"
}
expect() {  # expect STATUS PATTERN DIR
  set +e
  out="$(bash "$check" "$3" 2>&1)"
  got=$?
  set -e
  if [ "$got" -ne "$1" ] || ! grep -q -- "$2" <<<"$out"; then
    echo "FAIL on $3: expected exit $1 and '$2', got exit $got:"
    echo "$out"
    exit 1
  fi
}

make_tree "$tmp/good"
expect 0 "no include from a lower layer" "$tmp/good"

make_tree "$tmp/up"
printf '#include "trj/io/obj.hpp"\n' >>"$tmp/up/geometry/mesh.hpp"
expect 1 "geometry/mesh.hpp:3: geometry (layer 1) includes trj/io/ (layer 2)" "$tmp/up"

make_tree "$tmp/equal"
printf '#include "trj/config/json.hpp"\n' >>"$tmp/equal/geometry/mesh.hpp"
expect 1 "geometry (layer 1) includes trj/config/ (layer 1)" "$tmp/equal"

make_tree "$tmp/unranked"
mkdir -p "$tmp/unranked/extra"
printf '#pragma once\n' >"$tmp/unranked/extra/x.hpp"
expect 1 "folder src/trj/extra has no rank" "$tmp/unranked"

echo "check_layers_selftest: all four trees give the expected verdict"
