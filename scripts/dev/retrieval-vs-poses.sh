#!/usr/bin/env bash
# Built-in retrieval (token-mean descriptor) against a retrieval list made from GT poses (reloc3r pairs
# --from-poses), on the shared posed sets, for K = 2, 5, 10: one markdown table on stdout.
#   bash scripts/dev/retrieval-vs-poses.sh [MODEL] [RES]     (default: the golden small model at 224)
# Per set and K: the mean length of the pose-based lists (its angle limit can leave fewer than K), the recall of
# the built-in top K against the pose-based list's first K, and what a random K-subset would score (K/(N-1)),
# the mean GT rotation / centre distance between each query and the K images of either list, the largest
# --oracle localization error with either list (0 by construction: GT relative poses), and the median error
# of MODEL with either list.
set -euo pipefail
cd "$(dirname "$0")/../.."
model=${1:-../shared/golden/reloc3r-small}
res=${2:-224}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
r3() { node bin/reloc3r.mjs "$@" 2>>"$tmp/log"; }
maxerr='"\([.perQuery[].error.t_m] | max) \([.perQuery[].error.r_deg] | max)"'
sci() { printf '%.1e m, %.1e deg' $(jq -r "$maxerr" "$1"); }
mederr='"\(.median.t_m * 1000 | round / 1000) m, \(.median.r_deg * 100 | round / 100) deg"'
gt='"\(.retrievedGt.meanRotDeg * 10 | round / 10) deg, \(.retrievedGt.meanDistM * 1000 | round / 1000) m"'
echo "| set (N images) | K | pose list length | recall of built-in | random K-subset | GT rot / dist, pose list | GT rot / dist, built-in | oracle max error, pose list | oracle max error, built-in | model median error, pose list | model median error, built-in |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
for set in strecha_fountain_p11 tum_fr3_long_office middlebury_temple_sparse_ring; do
  db=../shared/data/$set
  for k in 2 5 10; do
    r3 pairs --from-poses --db "$db" --top "$k" --out "$tmp/poses.txt"
    r3 eval --visloc --db "$db" --queries "$db" --model "$model" --res "$res" --retrieve "$k" \
      --reference-pairs "$tmp/poses.txt" --json > "$tmp/builtin.json"
    jq -r '.perQuery[] | .name as $q | .database[] | "\($q) \(.)"' "$tmp/builtin.json" > "$tmp/builtin.txt"
    r3 eval --visloc --db "$db" --queries "$db" --oracle --pairs "$tmp/poses.txt" --json > "$tmp/oracle-poses.json"
    r3 eval --visloc --db "$db" --queries "$db" --oracle --pairs "$tmp/builtin.txt" --json > "$tmp/oracle-builtin.json"
    r3 eval --visloc --db "$db" --queries "$db" --model "$model" --res "$res" --pairs "$tmp/poses.txt" --json \
      > "$tmp/model-poses.json"
    n=$(jq '.databaseImages' "$tmp/builtin.json")
    len=$(awk '{c[$1]++} END {s = 0; for (q in c) s += c[q]; printf "%.2f", s / length(c)}' "$tmp/poses.txt")
    recall=$(jq -r '.reference.meanRecall * 1000 | round / 10' "$tmp/builtin.json")
    chance=$(awk -v k="$k" -v n="$n" 'BEGIN {x = k / (n - 1); printf "%.1f", 100 * (x > 1 ? 1 : x)}')
    echo "| $set ($n) | $k | $len | $recall% | $chance% | $(jq -r "$gt" "$tmp/oracle-poses.json") | $(jq -r "$gt" "$tmp/builtin.json") | $(sci "$tmp/oracle-poses.json") | $(sci "$tmp/oracle-builtin.json") | $(jq -r "$mederr" "$tmp/model-poses.json") | $(jq -r "$mederr" "$tmp/builtin.json") |"
  done
done
