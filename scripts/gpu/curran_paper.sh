#!/usr/bin/env bash
# Curran et al. 2016, Figs. 2-7, at the authors' length (configs/paper/ and configs/authors/, 20 runs
# each), as time-limited chunks that resume from checkpoints. Every config x variant is its own
# `jaxrl-hrc run --variant V --resume` process, all started at once: the Mountain Car 3D DRRL/IDRRL
# runs on the host's CPU cores (one pinned core each, a 20-seed step is latency bound there as on the
# card), the rest on the card under MPS. At LIMIT each run gets SIGTERM, finishes the chunk in flight,
# writes its checkpoint and stops; a run that did not finish then gets prefix tables from its last
# checkpoint (jaxrl_hrc.studies.curran.prefix: metrics.parquet, eval.parquet, prefix.json with the
# updates and episodes done). Last, the figure data (jaxrl_hrc.studies.curran) of each figure: the
# authors' block metric and our greedy evaluations, both config sets, as JSON (FIG_OPTS="" adds the
# PNG where matplotlib is installed; the GPU host has none, the PNGs are drawn from the JSON's tables).
#
#   LIMIT=480 OUT=runs/curran_paper BUNDLE=... bash scripts/gpu/curran_paper.sh
#
# Continue: the same command with the same OUT on a machine that holds its checkpoints (--resume
# picks each run up at its last chunk; finished runs are skipped by their summary.json).
# OUT, LIMIT (seconds, default 3600), BUNDLE, GPU: scripts/gpu/common.sh. The runs get SIGTERM at
# LIMIT - MARGIN (default 100 s: a chunk, <= ~45 s on an H100, plus the post-processing), so the whole
# script ends by about LIMIT. MPS=0: no MPS daemon of its own (another job on the card runs it).
# SETS (default "paper authors"); SPECS="FIG:VARIANT,... ..." (default: every figure; Fig. 3's
# Q-learning curve is Fig. 2's q, Fig. 4's 10,000 random states are Fig. 3's idrrl_random);
# CPU_RUNS: FIG or FIG_VARIANT names run on CPU cores (default: the MC3D DRRL/IDRRL runs);
# CFG_DIR (default configs; configs/quick for a dry run); JAXRL_HRC_CACHE: the demonstrations
# (default runs/curran_demos, filled by scripts/collect_demos.py on configs/{paper,authors}/*.yaml).
# A CPU dry run (minutes): GPU=cpu CFG_DIR=configs/quick LIMIT=200 OUT=/tmp/o SPECS="mc3d_fig2:q,drrl_d2" bash scripts/gpu/curran_paper.sh
set -u
export JAXRL_HRC_CACHE=${JAXRL_HRC_CACHE:-$PWD/runs/curran_demos}
source scripts/gpu/common.sh
# the runs stop MARGIN seconds before LIMIT (SIGTERM, then the chunk in flight and its checkpoint), so
# that the prefix tables, the figure data and the summary are written by LIMIT as well
MARGIN=${MARGIN:-100}
left() { echo $(( LIMIT - MARGIN - ($(date +%s) - T0) )); }
CFG_DIR=${CFG_DIR:-configs}
SETS=${SETS:-paper authors}
SPECS=${SPECS:-mc3d_fig2:q,drrl_d1,drrl_d2,drrl_d3 mc3d_fig3:idrrl_good,idrrl_bad,idrrl_random \
mc3d_fig4:idrrl_random_1k,idrrl_random_25k mc4d_fig5:q,idrrl_good swimmer3_fig6:q,idrrl swimmer6_fig7:q,idrrl}
CPU_RUNS=${CPU_RUNS-mc3d_fig2_drrl_d3 mc3d_fig3 mc3d_fig4}  # set but empty: none on the CPU
# SKIP: SET_FIG_VARIANT runs not started (default: the authors' swimmer IDRRL, whose demonstrations are the
# states of a whole Q-learning baseline run: 75M / 150M steps before learning starts)
SKIP=${SKIP:-authors_swimmer3_fig6_idrrl authors_swimmer6_fig7_idrrl}
RUN="python3 -m jaxrl_hrc.engine.cli run"
[ "${MPS:-1}" = 1 ] && mps_start  # MPS=0 where another job on the card manages MPS
# CPU runs get a core each (0, 1, ...); the card's runs share the cores left (their host threads)
plan=""; n_cpu=0
for set in $SETS; do
  for spec in $SPECS; do
    fig=${spec%%:*}
    for v in $(echo "${spec#*:}" | tr , " "); do
      dir=$OUT/$set/$fig/$v
      case " $SKIP " in *" ${set}_${fig}_$v "*) continue ;; esac
      [ -f "$dir/summary.json" ] && continue  # finished in an earlier job
      plat=$GPU; case " $CPU_RUNS " in *" $fig "*|*" ${fig}_$v "*) plat=cpu; n_cpu=$(( n_cpu + 1 )) ;; esac
      plan="$plan $set:$fig:$v:$plat"
    done
  done
done
n=$(nproc); gpu_cores=$(( n_cpu < n - 1 ? n_cpu : 0 ))-$(( n - 1 )); c=0; dirs=""; items=""
for item in $plan; do  # the cores of each run: a CPU run one of its own, card runs share the rest
  IFS=: read -r set fig v plat <<< "$item"; dirs="$dirs $OUT/$set/$fig/$v"
  if [ "$plat" = cpu ]; then cores=$(( c % n )); c=$(( c + 1 )); else cores=$gpu_cores; fi
  items="$items $set:$fig:$v:$plat:$cores"
done
start() {  # start SET FIG V PLAT CORES: one run in the background
  job "${1}_${2}_$3" $5 $4 $RUN $CFG_DIR/$1/curran_$2.yaml --variant $3 --out $OUT/$1/$2/$3 --resume --set run.plots=false
}
# the Q-learning runs need no demonstrations: they start at once. Each chain of figures that share
# demonstration specs (the MC3D figures; MC4D; each swimmer) collects its demonstrations on the host's
# cores (scripts/collect_demos.py: the trainers are built, which fills the cache) and then starts its
# DRRL / IDRRL runs, so no chain waits for another.
for item in $items; do IFS=: read -r set fig v plat cores <<< "$item"; [ "$v" = q ] && start $set $fig $v $plat $cores; done
mkdir -p $OUT/demos_logs
for set in $SETS; do
  for chain in "mc3d_fig2 mc3d_fig3 mc3d_fig4" mc4d_fig5 swimmer3_fig6 swimmer6_fig7; do
    mine=""; cfgs=""; vs=""
    for item in $items; do
      IFS=: read -r s f v plat cores <<< "$item"
      [ "$s" = "$set" ] && [ "$v" != q ] && case " $chain " in *" $f "*) mine="$mine $item"; vs="$vs $v"
        case " $cfgs " in *" $CFG_DIR/$s/curran_$f.yaml "*) ;; *) cfgs="$cfgs $CFG_DIR/$s/curran_$f.yaml" ;; esac ;; esac
    done
    [ -z "$mine" ] && continue
    ( JAX_PLATFORMS=cpu timeout "$(left)" python3 scripts/collect_demos.py $cfgs --variant $(echo $vs | tr ' ' '\n' | sort -u) \
        > $OUT/demos_logs/${set}_${chain%% *}.log 2>&1
      for item in $mine; do IFS=: read -r s f v plat cores <<< "$item"; start $s $f $v $plat $cores; done
      wait ) &
  done
done
wait
[ "${MPS:-1}" = 1 ] && mps_stop
# prefix tables of the runs that stopped at LIMIT (CPU, in parallel: building a trainer is host work)
for dir in $dirs; do
  [ -f "$dir/summary.json" ] || [ ! -d "$dir/checkpoints" ] && continue
  ( JAX_PLATFORMS=cpu timeout 120 python3 -m jaxrl_hrc.studies.curran.prefix "$dir" > "$dir/prefix.log" 2>&1 ) &
done
wait
# figure data: both config sets of each figure in one PNG + JSON
mkdir -p $OUT/figures
for spec in $SPECS; do
  fig=${spec%%:*}; sets=""
  for set in $SETS; do
    for v in $(echo "${spec#*:}" | tr , " "); do
      [ -f "$OUT/$set/$fig/$v/metrics.parquet" ] && sets="$sets --set $set:$v=$OUT/$set/$fig/$v"
    done
  done
  [ -n "$sets" ] && JAX_PLATFORMS=cpu timeout 60 python3 -m jaxrl_hrc.studies.curran $OUT/figures/$fig.png $sets \
    --title "Curran et al. 2016 $fig" --json $OUT/figures/$fig.json ${FIG_OPTS:---no-plot} >> $OUT/figures/log.txt 2>&1
done
# the summary (docs/results/idrrl_paper.json's format) of every run with tables
JAX_PLATFORMS=cpu timeout 60 python3 -m jaxrl_hrc.studies.curran.report $OUT > $OUT/idrrl_paper.json 2> $OUT/report.log
# what each run reached (finished: summary.json; stopped: prefix.json)
for dir in $dirs; do
  if [ -f "$dir/summary.json" ]; then echo "$dir finished"; elif [ -f "$dir/prefix.json" ]; then echo "$dir prefix $(cat $dir/prefix.json)"; else echo "$dir nothing"; fi
done | tee $OUT/status.txt
# the checkpoints stay on this host for a continuation; they are too big to travel (50 MB-17 GB each).
# DROP_TABLES=1 also removes the per-episode tables (megabytes each) once the figure data and the
# summary above hold what the docs need
[ "${DROP_CHECKPOINTS:-0}" = 1 ] && rm -rf $OUT/*/*/*/checkpoints
[ "${DROP_TABLES:-0}" = 1 ] && rm -f $OUT/*/*/*/metrics.parquet
exit 0
