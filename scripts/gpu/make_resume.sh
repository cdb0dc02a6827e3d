#!/usr/bin/env bash
# After a device call whose HRC suite did not finish: build .resume/ (carried by the next call,
# unpacked by common.sh) from that call's parts in DIR. Checkpoints of groups whose evaluation
# finished are dropped (the suite needs them only to train on or to evaluate), so the carry
# stays under the device tool's 64 MiB with .site.
#   scripts/gpu/make_resume.sh DIR
set -eu
cd "$(dirname "$0")/../.."
SRC=$1; W=$(mktemp -d)
cat "$SRC"/r.tar.xz.* | tar xJf - -C "$W"
for ck in "$W"/r/hrc/train/*/checkpoints; do
  [ -d "$ck" ] || continue
  g=$(basename "$(dirname "$ck")")
  [ -f "$W/r/hrc/eval/$g.npz" ] && rm -rf "$ck" && echo "dropped checkpoints of finished group $g"
done
rm -rf .resume; mkdir -p .resume
(cd "$W" && tar cf - r | xz -T0 -6) | split -b 15M -d - .resume/r.tar.xz.
rm -rf "$W"; du -sh .resume
