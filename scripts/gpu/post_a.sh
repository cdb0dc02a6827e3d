#!/usr/bin/env bash
# On the CPU machine, after device call A: unpack its parts (directory $1), merge the per-variant
# folders, plot, assemble the HRC suite (plots on this CPU) and write the docs/results JSON files.
set -eu
cd "$(dirname "$0")/../.."
SRC=$1; W=${2:-runs/call_a}
rm -rf "$W"; mkdir -p "$W"; cat "$SRC"/r.tar.xz.* | tar xJf - -C "$W"
R=$W/r
PY="env PYTHONPATH=. .venv/bin/python"
CMD="bash scripts/gpu/experiments_a.sh"
have() { for d in "$@"; do [ -f "$d/summary.json" ] && echo "$d"; done; return 0; }  # (set -e)
merge() {  # merge NAME EXPERIMENT DIR...
  local name=$1 exp=$2; shift 2
  local dirs; dirs=$(have "$@")
  [ -n "$dirs" ] && $PY scripts/merge_runs.py $dirs --out docs/results/$name --experiment $exp --command "$CMD" || true
}
# what call A runs on the GPU; the Swimmer3 comparison goes to its own folder so that the
# committed CPU one (docs/results/generalisation_sw3) is kept for comparison
merge idrrl_swimmer6_gpu idrrl_swimmer6 $R/swimmer6/{q,idrrl}  # GEN_SW6=1 only; the CPU's 20 runs stay in idrrl_swimmer6
merge generalisation_sw3_gpu generalisation_swimmer3 $R/gen_sw3/{q,drrl,idrrl,vqql,cmac_1d,evolution}
# the HRC suite: every stage that finished on the device is skipped; plots are drawn here
if [ -d $R/hrc ]; then
  rm -rf runs/hrc; cp -r $R/hrc runs/hrc
  $PY scripts/hrc_suite.py --config ${HRC_CONFIG:-configs/hrc_suite.yaml} --out runs/hrc --quiet --assemble-only || echo "hrc assembly incomplete"
fi
cat $R/jobs.txt
