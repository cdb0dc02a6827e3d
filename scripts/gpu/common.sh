# Sourced by the device-call scripts in scripts/gpu/: unpack the carried Python bundle, set the
# environment, and define `job` (a background run under taskset + timeout, logged to jobs.txt)
# and `pack` (results into at most 8 files of <= 15 MiB under $OUT, the device tool's limit).
# The bundle .site/siteX.tar.xz is made on the CPU machine by scripts/gpu/make_bundle.sh;
# the benchmark call carries the wheels of .whl_a instead (see ../shared/gpu/README.md).
T0=$(date +%s)
LIMIT=${LIMIT:-540}                      # seconds after T0 by which every job must have stopped
left() { echo $(( LIMIT - ($(date +%s) - T0) )); }
mkdir -p /tmp/site
if [ "${NO_BUNDLE:-0}" = 1 ]; then     # a dry run on the CPU machine: its own environment
  :
elif [ -f .site/siteX.tar.xz ]; then     # experiments: carry .site (pyarrow included, no brax)
  tar xJf .site/siteX.tar.xz -C /tmp/site || { echo "bundle unpack failed"; exit 1; }
  for peer in benchX gymnaxX; do       # the benchmark peers (benchX: brax + gymnax; gymnaxX: gymnax), when carried too
    if [ -f .site/$peer.tar.xz ]; then
      tar xJf .site/$peer.tar.xz -C /tmp/site || { echo "peer bundle $peer unpack failed"; exit 1; }
    fi
  done
else                                   # benchmarks: carry .whl_a (brax, gymnax; no pyarrow)
  python3 -m pip install -q --no-index --no-deps --no-compile --no-cache-dir --target /tmp/site .whl_a/*.whl || exit 1
fi
export PYTHONPATH=/tmp/site:$PWD PYTHONUNBUFFERED=1 JAXRL_HRC_CACHE=$PWD/.cache_demos TQDM_DISABLE=1 \
       XLA_PYTHON_CLIENT_PREALLOCATE=false
R=/tmp/r; mkdir -p $R/logs
# a later call continues an earlier one: carry .resume (made by scripts/gpu/make_resume.sh from the
# last call's parts: compressed, without the checkpoints of finished groups); the HRC suite resumes
# from its checkpoints and skips finished stages; the new parts hold both calls' results
if ls .resume/r.tar.xz.* >/dev/null 2>&1; then
  cat .resume/r.tar.xz.* | tar xJf - -C /tmp && mv $R/logs $R/logs_prev_$T0 && mkdir -p $R/logs && echo "resumed from .resume ($(du -sh .resume | cut -f1))" >> $R/jobs.txt
fi
{ nvidia-smi -L; nproc; lscpu | grep -E "Model name|^CPU\(s\)"; } >> $R/machine.txt 2>&1
CPU_XLA=""  # taskset to one core is enough (measured faster than the single-thread XLA flags)
job() {  # [NICE=n] [GPU_XLA=flags] job NAME CORES PLATFORM(cpu|cuda) CMD...  (runs in the background)
  local name=$1 cores=$2 plat=$3; shift 3
  ( s=$(date +%s)
    if [ "$plat" = cpu ]; then export XLA_FLAGS="$CPU_XLA"; else export XLA_FLAGS="${GPU_XLA:-}"; fi
    JAX_PLATFORMS=$plat nice -n "${NICE:-0}" taskset -c "$cores" timeout "$(left)" "$@" > "$R/logs/$name.log" 2>&1; rc=$?
    echo "$name rc=$rc start_s=$((s - T0)) wall_s=$(( $(date +%s) - s )) platform=$plat cores=$cores" >> $R/jobs.txt ) &
}
pack() {  # everything under $R but the tabular checkpoints (GBs), xz-compressed, in <= 15 MiB parts
  # (the HRC suite's PPO checkpoints, about 6 MB compressed per group, let a later call resume it)
  (cd /tmp && tar cf - --exclude='r/swimmer6/*/checkpoints' --exclude='r/gen_sw3/*/checkpoints' r | xz -T0 -6 > /tmp/r.tar.xz) && split -b 15M -d /tmp/r.tar.xz "$OUT/r.tar.xz."
  ls -la "$OUT"
}
mps_start() {  # MPS, so that several processes' small kernels overlap on the GPU (else time slicing)
  export CUDA_MPS_PIPE_DIRECTORY=/tmp/mps CUDA_MPS_LOG_DIRECTORY=/tmp/mps_log; mkdir -p /tmp/mps /tmp/mps_log
  if nvidia-cuda-mps-control -d 2>>$R/mps.txt && JAX_PLATFORMS=cuda timeout 30 python3 -c "import jax; print(jax.numpy.ones(3).sum())" >>$R/mps.txt 2>&1; then
    echo "MPS on" >> $R/mps.txt
  else
    echo quit | nvidia-cuda-mps-control 2>/dev/null; unset CUDA_MPS_PIPE_DIRECTORY CUDA_MPS_LOG_DIRECTORY; echo "MPS off" >> $R/mps.txt
  fi
}
