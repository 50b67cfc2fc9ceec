#!/usr/bin/env bash
# The library's folders form a one-way stack: a file may include headers of its
# own folder and of folders of a lower rank, never of a higher or an equal one.
# Prints every include that breaks this and exits 1 if there is any.
# Usage: tests/layers/check_layers.sh [source root, default: the repository's src/trj]
set -euo pipefail
root="${1:-$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)/src/trj}"
# rank: lower layers first. Folders of the same rank must not include each other.
declare -A rank=(
  [core]=0
  [config]=1 [geometry]=1
  [io]=2
  [body]=3
  [nn]=4 [render]=4 [data]=4 [dist]=4
  [train]=5
  [retarget]=6
  [eval]=7
)
status=0
for dir in "$root"/*/; do
  from="$(basename "$dir")"
  if [ -z "${rank[$from]+x}" ]; then
    echo "check_layers: folder src/trj/$from has no rank: add it to ${BASH_SOURCE[0]}"
    status=1
    continue
  fi
  while IFS= read -r hit; do
    file="${hit%%:*}"
    rest="${hit#*:}"
    line="${rest%%:*}"
    to="$(sed -n 's|.*#include "trj/\([a-z_]*\)/.*|\1|p' <<<"$rest")"
    [ -z "$to" ] || [ "$to" = "$from" ] && continue
    if [ -z "${rank[$to]+x}" ]; then
      echo "${file#"$root"/}:$line: includes trj/$to/, a folder with no rank"
      status=1
    elif [ "${rank[$to]}" -ge "${rank[$from]}" ]; then
      echo "${file#"$root"/}:$line: $from (layer ${rank[$from]}) includes trj/$to/ (layer ${rank[$to]})"
      status=1
    fi
  done < <(grep -Hn '#include "trj/' "$dir"* 2>/dev/null || true)
done
if [ "$status" -eq 0 ]; then echo "check_layers: no include from a lower layer to a higher one"; fi
exit "$status"
