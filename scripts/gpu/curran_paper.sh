#!/usr/bin/env bash
# Curran et al. 2016, Figs. 2-7, at the authors' length (configs/paper/ and configs/authors/, 20 runs
# each), as time-limited runs that resume from checkpoints. Every config x variant is its own
# `jaxrl-hrc run --variant V --resume` process on the card (backend fused, BACKEND=xla for the XLA
# programs), all started at once under MPS. At LIMIT - MARGIN each run gets SIGTERM, finishes the
# chunk in flight, writes its checkpoint and stops; a run that did not finish then gets prefix
# tables from that checkpoint (jaxrl_hrc.studies.curran.prefix: metrics.parquet, eval.parquet,
# prefix.json with the updates and episodes done). Last, the figure data (jaxrl_hrc.studies.curran)
# of each figure: the authors' block metric and our greedy evaluations, both config sets, as JSON.
#
#   LIMIT=300 OUT=runs/curran_paper bash scripts/gpu/curran_paper.sh
#
# Continue: the same command with the same OUT on a machine that holds its checkpoints (--resume
# picks each run up where it stopped; finished runs are skipped by their summary.json).
#
# What comes back from a call that may be cut: $OUT/curran_paper.tgz, rewritten (atomically) every
# PACK_S seconds (default 30) and at the end, holds every small file under $OUT (summaries,
# prefix.json, eval tables, figure JSON, logs, the demonstrations; no checkpoints, and per-episode
# tables only below 4 MB), so a call cut short still returns what had finished.
#
# Environment: OUT, LIMIT (seconds, default 3600), BUNDLE, GPU: scripts/gpu/common.sh.
#   MARGIN     the runs get SIGTERM at LIMIT - MARGIN (default 60 s: the chunk in flight, <= ~10 s
#              on an H100 with the configs' chunks, its checkpoint, the prefix tables, figure data)
#   EARLY      "SET_FIG_V:SECONDS ..." runs stopped that many seconds before the others (default:
#              the paper set's Swimmer6 IDRRL, whose checkpoint of 9 hashed stage tables is ~22 GB)
#   SETS       default "paper authors"
#   SPECS      "FIG:VARIANT,... ..." (default: every figure; Fig. 3's Q-learning curve is Fig. 2's q,
#              Fig. 4's 10,000 random states are Fig. 3's idrrl_random)
#   SKIP       SET_FIG_V runs not started (default: the authors' swimmer IDRRL, whose demonstrations
#              are the states of a whole Q-learning baseline run: 75M / 150M XLA steps before its
#              learning starts, more than a call; and the paper set's Swimmer6 IDRRL: its 12 stage
#              tables of 20 seeds hold 5.8e9 weights, past the fused kernel's int32 flat offsets,
#              and on a shared card under MPS its illegal-address fault ends every other run too)
#   BACKEND    static.backend of every run (default fused: a config the kernel does not cover fails
#              at once with the reason instead of running slowly; auto / xla). A run that fails
#              otherwise while FALLBACK_S (default 90) seconds are left runs again with xla (its
#              failed folder kept as V.failed_fused)
#   CKPT_EVERY 1 (default): a checkpoint after every chunk, so a run that dies (a fault of another
#              MPS client ends them all) keeps what it did up to its last chunk; 0: only at the signal
#   CPU_RUNS   FIG or FIG_VARIANT names run on host cores instead (default none)
#   CFG_DIR    default configs; configs/quick for a dry run
#   JAXRL_HRC_CACHE  the demonstrations (default $OUT/demo_cache, packed with the results);
#              DEMOS_FROM: a folder of demonstrations collected elsewhere, e.g. an earlier call's
#              demo_cache (its demos/ is copied in first: the files this host would collect, keyed
#              by env, spec, dtype and demonstrator backend)
#   DEMO_LIMIT seconds each demonstration chain may take (default: until LIMIT - MARGIN)
#   DROP_CHECKPOINTS=1 removes the checkpoints at the end (no continuation on this host)
# A CPU dry run (minutes): GPU=cpu CFG_DIR=configs/quick LIMIT=150 MARGIN=40 OUT=/tmp/o SPECS="mc3d_fig2:q,drrl_d2" bash scripts/gpu/curran_paper.sh
set -u
cache=${JAXRL_HRC_CACHE:-}
source scripts/gpu/common.sh
export JAXRL_HRC_CACHE=${cache:-$OUT/demo_cache}  # under OUT: the demonstrations travel back in the tarball
MARGIN=${MARGIN:-60}
left() { echo $(( LIMIT - MARGIN - ($(date +%s) - T0) )); }
CFG_DIR=${CFG_DIR:-configs}
SETS=${SETS:-paper authors}
SPECS=${SPECS:-mc3d_fig2:q,drrl_d1,drrl_d2,drrl_d3 mc3d_fig3:idrrl_good,idrrl_bad,idrrl_random \
mc3d_fig4:idrrl_random_1k,idrrl_random_25k mc4d_fig5:q,idrrl_good swimmer3_fig6:q,idrrl swimmer6_fig7:q,idrrl}
CPU_RUNS=${CPU_RUNS:-}
SKIP=${SKIP:-authors_swimmer3_fig6_idrrl authors_swimmer6_fig7_idrrl paper_swimmer6_fig7_idrrl}
EARLY=${EARLY:-paper_swimmer6_fig7_idrrl:60}
BACKEND=${BACKEND:-fused}
PACK_S=${PACK_S:-30}
CKPT=true; [ "${CKPT_EVERY:-1}" = 0 ] && CKPT=false
RUN="python3 -m jaxrl_hrc.engine.cli run"
if [ -n "${DEMOS_FROM:-}" ] && [ -d "$DEMOS_FROM/demos" ]; then
  mkdir -p "$JAXRL_HRC_CACHE/demos" && cp -rn "$DEMOS_FROM/demos/." "$JAXRL_HRC_CACHE/demos/"
fi
{ echo "start $(date -u +%FT%TZ) limit=$LIMIT margin=$MARGIN backend=$BACKEND"; git log -1 --format=%H 2>/dev/null; } > "$OUT/batch.txt"
pack() {  # the small files under OUT into OUT/curran_paper.tgz (written whole, then renamed)
  ( cd "$OUT" && find . -type f ! -path '*/checkpoints/*' ! -name '*.tgz*' \( -path './demo_cache/*' -o ! -name '*.npz*' \) -size -4M -print0 |
      tar czf curran_paper.tgz.tmp --null -T - 2>/dev/null && mv -f curran_paper.tgz.tmp curran_paper.tgz )
}
( while sleep "$PACK_S"; do pack; done ) &
PACKER=$!
wait_runs() { local p; p=$(jobs -p | grep -vx -e "$PACKER" -e "${WATCHDOG:-x}"); [ -n "$p" ] && wait $p; true; }  # all but packer and watchdog
[ "${MPS:-1}" = 1 ] && mps_start  # MPS=0 where another job on the card manages MPS
plan=""
for set in $SETS; do
  for spec in $SPECS; do
    fig=${spec%%:*}
    for v in $(echo "${spec#*:}" | tr , " "); do
      case " $SKIP " in *" ${set}_${fig}_$v "*) continue ;; esac
      [ -f "$OUT/$set/$fig/$v/summary.json" ] && continue  # finished in an earlier job
      plat=$GPU; case " $CPU_RUNS " in *" $fig "*|*" ${fig}_$v "*) plat=cpu ;; esac
      plan="$plan $set:$fig:$v:$plat"
    done
  done
done
n=$(nproc); c=0; dirs=""; items=""
for item in $plan; do  # a CPU run gets a core of its own (0, 1, ...), card runs share them all
  IFS=: read -r set fig v plat <<< "$item"; dirs="$dirs $OUT/$set/$fig/$v"
  if [ "$plat" = cpu ]; then cores=$(( c % n )); c=$(( c + 1 )); else cores=0-$(( n - 1 )); fi
  items="$items $set:$fig:$v:$plat:$cores"
done
mkdir -p "$OUT/pids"
launch() {  # launch BACKEND SET FIG V PLAT CORES: one run in the background under `timeout`, which
  # sends one SIGTERM EARLY seconds before the others' (the run finishes its chunk, checkpoints and
  # stops); its pid goes to OUT/pids for the hard stop below. Logged to jobs.txt as common.sh's job.
  local early=0 e b=$1 name="${2}_${3}_$4" lim; shift
  for e in $EARLY; do [ "${e%%:*}" = "$name" ] && early=${e##*:}; done
  lim=$(( $(left) - early ))
  if [ "$lim" -le 0 ]; then echo "$name rc=124 start_s=$(( $(date +%s) - T0 )) wall_s=0 platform=$4 cores=$5" >> "$OUT/jobs.txt"; return; fi
  ( s=$(date +%s); [ "$4" = cpu ] && export XLA_FLAGS=""
    JAX_PLATFORMS=$4 nice -n "${NICE:-0}" taskset -c "$5" timeout "$lim" $RUN $CFG_DIR/$1/curran_$2.yaml --variant $3 \
      --out $OUT/$1/$2/$3 --resume --set run.plots=false --set static.backend=$b --set run.checkpoint=$CKPT \
      > "$OUT/logs/$name.log" 2>&1 &
    echo $! > "$OUT/pids/$name"; wait $!; rc=$?; rm -f "$OUT/pids/$name"
    echo "$name rc=$rc start_s=$((s - T0)) wall_s=$(( $(date +%s) - s )) platform=$4 cores=$5 backend=$b" >> "$OUT/jobs.txt" ) &
}
# hard stop: a run still busy HARD seconds (default 25) before LIMIT (a chunk that outlived its
# SIGTERM, e.g. one still compiling) gets a second SIGTERM through its `timeout`, which abandons the
# chunk in flight at once (its last checkpoint stays), so that the post-processing ends by LIMIT
( sleep $(( LIMIT - ${HARD:-25} - ($(date +%s) - T0) )) 2>/dev/null
  busy=""
  for f in "$OUT"/pids/*; do
    [ -f "$f" ] && p=$(cat "$f") && kill -TERM "$p" 2>/dev/null && busy="$busy $p" && echo "hard stop $(basename "$f")" >> "$OUT/jobs.txt"
  done
  sleep 1; for p in $busy; do pkill -TERM -P "$p" 2>/dev/null; done ) &  # the runs themselves (timeout's children): a second signal
WATCHDOG=$!
start() {  # start SET FIG V PLAT CORES; a run that fails (not finished, not stopped by the limit)
  # while FALLBACK_S seconds are left is started again with the XLA programs in a fresh folder
  ( launch $BACKEND "$@"; wait
    rc=$(grep "^${1}_${2}_$3 rc=" $OUT/jobs.txt | tail -1 | sed 's/.* rc=\([0-9]*\).*/\1/')
    case "$rc" in 0|124|143|"") exit 0 ;; esac
    [ "$BACKEND" = xla ] || [ "$(left)" -lt "${FALLBACK_S:-90}" ] && exit 0
    echo "${1}_${2}_$3 failed with backend $BACKEND (rc=$rc): again with xla" >> $OUT/jobs.txt
    rm -rf "$OUT/$1/$2/$3.failed_$BACKEND"
    [ -d "$OUT/$1/$2/$3" ] && mv "$OUT/$1/$2/$3" "$OUT/$1/$2/$3.failed_$BACKEND"; launch xla "$@"; wait ) &
}
# Runs whose demonstrations are recorded from a Q-learner's training (`source: training`, an XLA
# scan: the Mountain Car good and bad sets, ~3M steps) wait for one collection per chain of runs
# that share the spec (scripts/collect_demos.py on the host's cores builds the trainers, which
# fills the cache; a hit costs nothing); every other run starts at once (Q-learning; random
# states; the paper set's swimmer demonstrators, which train as fused Trainers inside the run).
# (MC4D's good set, 4 demonstrators x 4M steps, took > 200 s on the host's cores: its run collects
# it itself, on the card's XLA program)
CHAINS=${CHAINS:-mc3d_fig2:drrl_d1,drrl_d2,drrl_d3+mc3d_fig3:idrrl_good mc3d_fig3:idrrl_bad}
chained=" "
for chain in $CHAINS; do for part in $(echo $chain | tr + " "); do
  for v in $(echo "${part#*:}" | tr , " "); do chained="$chained${part%%:*}_$v "; done; done; done
for item in $items; do
  IFS=: read -r set fig v plat cores <<< "$item"
  case "$chained" in *" ${fig}_$v "*) ;; *) start $set $fig $v $plat $cores ;; esac
done
mkdir -p $OUT/demos_logs
for set in $SETS; do
  for chain in $CHAINS; do
    mine=""; cfgs=""; vs=""
    for item in $items; do
      IFS=: read -r s f v plat cores <<< "$item"
      [ "$s" = "$set" ] || continue
      for part in $(echo $chain | tr + " "); do
        [ "${part%%:*}" = "$f" ] && case ",${part#*:}," in *",$v,"*) mine="$mine $item"; vs="$vs $v"
          case " $cfgs " in *" $CFG_DIR/$s/curran_$f.yaml "*) ;; *) cfgs="$cfgs $CFG_DIR/$s/curran_$f.yaml" ;; esac ;; esac
      done
    done
    [ -z "$mine" ] && continue
    name=${set}_$(echo "${chain%%,*}" | tr -c 'A-Za-z0-9_\n' _)
    ( lim=$(left); [ -n "${DEMO_LIMIT:-}" ] && [ "$DEMO_LIMIT" -lt "$lim" ] && lim=$DEMO_LIMIT
      [ "$lim" -le 0 ] && exit 0  # no time left (timeout 0 would mean no limit)
      s0=$(date +%s)
      JAX_PLATFORMS=cpu timeout "$lim" python3 scripts/collect_demos.py $cfgs --variant $(echo $vs | tr ' ' '\n' | sort -u) \
        > $OUT/demos_logs/$name.log 2>&1
      echo "demos $name rc=$? wall_s=$(( $(date +%s) - s0 ))" >> $OUT/jobs.txt
      for item in $mine; do IFS=: read -r s f v plat cores <<< "$item"; start $s $f $v $plat $cores; done
      wait ) &
  done
done
wait_runs
# prefix tables of the runs that stopped at LIMIT, in parallel on the runs' platform: the trainer
# is rebuilt from the run's config.yaml, its demonstrations come from the cache, whose key names
# the demonstrators' backend (fused on a card), so the rebuild must resolve it as the run did
for item in $items; do
  IFS=: read -r set fig v plat cores <<< "$item"; dir=$OUT/$set/$fig/$v
  [ -f "$dir/summary.json" ] || [ ! -d "$dir/checkpoints" ] && continue
  plim=$(( LIMIT - ($(date +%s) - T0) - 25 )); [ "$plim" -lt 20 ] && plim=20  # the figures and summary after it
  ( JAX_PLATFORMS=$plat timeout $plim python3 -m jaxrl_hrc.studies.curran.prefix "$dir" > "$dir/prefix.log" 2>&1 ) &
done
wait_runs
[ "${MPS:-1}" = 1 ] && mps_stop
pack
# figure data: both config sets of each figure in one JSON (FIG_OPTS="" adds a PNG where matplotlib is)
mkdir -p $OUT/figures
for spec in $SPECS; do
  fig=${spec%%:*}; sets=""
  for set in $SETS; do
    for v in $(echo "${spec#*:}" | tr , " "); do
      [ -f "$OUT/$set/$fig/$v/metrics.parquet" ] && sets="$sets --set $set:$v=$OUT/$set/$fig/$v"
    done
  done
  [ -n "$sets" ] && JAX_PLATFORMS=cpu timeout 30 python3 -m jaxrl_hrc.studies.curran $OUT/figures/$fig.png $sets \
    --title "Curran et al. 2016 $fig" --json $OUT/figures/$fig.json ${FIG_OPTS:---no-plot} >> $OUT/figures/log.txt 2>&1 &
done
wait_runs
# the summary (docs/results/idrrl_paper.json's format) of every run with tables
JAX_PLATFORMS=cpu timeout 30 python3 -m jaxrl_hrc.studies.curran.report $OUT > $OUT/idrrl_paper.json 2> $OUT/report.log
for dir in $dirs; do  # what each run reached (finished: summary.json; stopped: prefix.json)
  if [ -f "$dir/summary.json" ]; then echo "$dir finished"; elif [ -f "$dir/prefix.json" ]; then echo "$dir prefix $(cat $dir/prefix.json | tr -d '\n ')"; else echo "$dir nothing"; fi
done > $OUT/status.txt
echo "end $(date -u +%FT%TZ) wall_s=$(( $(date +%s) - T0 ))" >> "$OUT/batch.txt"
kill $PACKER $WATCHDOG 2>/dev/null; wait $PACKER $WATCHDOG 2>/dev/null
pack
# the checkpoints stay on this host for a continuation (50 MB-22 GB each: too big to travel)
[ "${DROP_CHECKPOINTS:-0}" = 1 ] && rm -rf $OUT/*/*/*/checkpoints
exit 0
