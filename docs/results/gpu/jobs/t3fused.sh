#!/usr/bin/env bash
# GPU job of issue 44: T3's width curve on MJX Warp (and Warp's graph capture modes), the fused MJX path
# beside the host MJX path at T2's width, and T1.  One step per call, the machine kept warm between calls:
#   bash docs/results/gpu/jobs/t3fused.sh install   # .wpm carried: the MuJoCo packages, Warp's small files
#   bash docs/results/gpu/jobs/t3fused.sh none      # .wp1, .wp2 carried (parts of Warp's library)
#   bash docs/results/gpu/jobs/t3fused.sh t3        # .wp3 carried: Warp joined, then T3's widths
#   bash docs/results/gpu/jobs/t3fused.sh fused     # T2's grid at scale 0.666 on --backend mjx-fused
#   bash docs/results/gpu/jobs/t3fused.sh mjx       # the same on --backend mjx (host loop, Warp physics)
#   bash docs/results/gpu/jobs/t3fused.sh t1        # T1, --backend auto
# The code is runs/code-snap: carried as `git archive HEAD lppa_jax experiments assets pyproject.toml`, or a
# link to the working tree (`rm -rf runs/code-snap && ln -s "$PWD" runs/code-snap`, as the 2026-12-25 fused and
# mjx steps ran).  The packages go to /tmp/site, which stays while the machine is warm.
set -u
export PYTHONUNBUFFERED=1 PYTHONPATH=/tmp/site
step=${1:?step}
log() { echo "$(date -u +%H:%M:%S) $*" | tee -a "$OUT/steps.txt"; }
case $step in
install)
  mkdir -p /tmp/site
  tar xJf .wpm/mujoco-site.tar.xz -C /tmp/site && tar xJf .wpm/warp-rest.tar.xz -C /tmp/site || exit 1
  { nvidia-smi; echo "nproc $(nproc)"; lscpu | grep -E 'Model name|^CPU\(s\)'; } > "$OUT/gpu.txt" 2>&1
  (cd runs/code-snap && python3 -c "import mujoco, jax; print('mujoco', mujoco.__version__, 'jax', jax.__version__, jax.devices())") >> "$OUT/gpu.txt" 2>&1
  log "installed"; cat "$OUT/gpu.txt"; exit 0 ;;
none) ls -la .wp1 .wp2 .wp3 2>&1; exit 0 ;;
esac
if [ ! -f /tmp/site/warp/bin/warp.so ]; then
  mkdir -p /tmp/site/warp/bin
  cat .wp1/p1 .wp2/p2 .wp3/p3 | xz -d > /tmp/site/warp/bin/warp.so || exit 1
  sha256sum /tmp/site/warp/bin/warp.so | tee -a "$OUT/steps.txt"
fi
cd runs/code-snap
python3 -c "import warp, jax; print('warp', warp.__version__, 'jax', jax.__version__, jax.devices())" 2>&1 | tee -a "$OUT/steps.txt"
case $step in
t3)
  log "T3 widths"
  timeout -k 10 330 python3 -m experiments.bench world --impl warp --sizes 4096,8192,16384,32768 \
    --c-sizes 4096,8192,16384,32768 --c-repeats 1 --plan-sizes none --json "$OUT/t3_widths.json" > "$OUT/t3_widths.log" 2>&1
  log "rc=$?"
  log "graph modes"
  timeout -k 10 150 python3 -m experiments.bench world --impl warp --sizes 4096,16384 --graph-modes NONE,WARP_STAGED \
    --c-sizes none --plan-sizes none --json "$OUT/t3_graph.json" > "$OUT/t3_graph.log" 2>&1
  log "rc=$?" ;;
fused|mjx)
  backend=$step; [ "$step" = fused ] && backend=mjx-fused
  log "T2 scale 0.666 backend $backend"
  timeout -k 20 ${2:-500} python3 -m experiments.bench sweep --targets T2 --scale 0.666 --backend "$backend" \
    --json "$OUT/t2_$step.json" > "$OUT/t2_$step.log" 2>&1
  log "rc=$?" ;;
t1)
  log "T1"
  timeout -k 20 ${2:-540} python3 -m experiments.bench sweep --targets T1 --json "$OUT/t1.json" > "$OUT/t1.log" 2>&1
  log "rc=$?" ;;
esac
grep -v -c "solver iterations limit reached" "$OUT"/*.log 2>/dev/null | head
tail -n 40 "$OUT"/*.log | grep -v "solver iterations limit reached"
