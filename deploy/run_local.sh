#!/usr/bin/env bash
# The local launcher: a whole distributed run on this machine over the loopback DDS profile.
#   deploy/run_local.sh [--algo dppoil|ppo|mappo] [--episodes N] [--groups G] [--replicas E]
#                       [--config F] [--out DIR] [--seed S] [--async] [--sync-lag 0|1]
#                       [--secure [--signed] [--pki DIR]]
# Starts the learner, the expert generator (DPPOIL) and G x N rollout workers as separate
# processes, one log each in the run folder; shows one live progress line; stops every process
# cleanly on Ctrl-C or at the end; then writes the evaluation report and two images: the learning
# curve and the trajectories. Expects a built tree (deploy/setup.sh run builds it first).
# --secure: DDS Security (docs/security.md), every process as its role's identity of the PKI in
# DIR (default runs/pki, made by deploy/security/make_pki.sh if absent, reused otherwise);
# --signed takes the signed-only governance instead of the encrypting one.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
. "$here/deploy/launch_lib.sh"
bin=${UAVMEC_BIN:-$here/build/bin}
algo_flag=() episodes=4000 groups=1 replicas=16 seed=1 async="" sync_lag=()
config=$here/deploy/configs/paper.pbtxt
out="" secure=0 signed=0 pki=$here/runs/pki
while [ $# -gt 0 ]; do
  case "$1" in
    --algo) algo_flag=(--algo "$2"); shift 2 ;;
    --episodes) episodes=$2; shift 2 ;;
    --groups) groups=$2; shift 2 ;;
    --replicas) replicas=$2; shift 2 ;;
    --config) config=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --async) async=--async; shift ;;
    --sync-lag) sync_lag=(--sync-lag "$2"); shift 2 ;;
    --secure) secure=1; shift ;;
    --signed) signed=1; shift ;;
    --pki) pki=$2; shift 2 ;;
    -h|--help) sed -n '2,14p' "$0"; exit 0 ;;
    *) echo "run_local.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
for b in uavmec_learner uavmec_worker uavmec_expert uavmec_eval uavmec_plot; do
  [ -x "$bin/$b" ] || { echo "run_local.sh: $bin/$b missing: run 'bash deploy/setup.sh build' first" >&2; exit 2; }
done
[ -f "$config" ] || { echo "run_local.sh: config $config not found" >&2; exit 2; }
run="uavmec-$(date +%Y%m%d-%H%M%S)-$$"
out=${out:-$here/runs/$run}
mkdir -p "$out"
export CYCLONEDDS_URI=${CYCLONEDDS_URI:-file://$here/deploy/dds/loopback.xml}
# as_role ROLE CMD...: becomes CMD (exec), as that role's identity when --secure (one worker
# identity per host). Only ever called in a background subshell (start_role), which the exec
# replaces: the pid the launcher keeps is then the process itself, so its TERM reaches it (a
# subshell waiting on CMD would die and leave CMD running).
as_role() { shift; exec "$@"; }
if [ "$secure" -eq 1 ]; then
  host=$(hostname)
  if [ ! -d "$pki/ca" ]; then
    "$here/deploy/security/make_pki.sh" init "$pki" --hosts "$host" > "$out/pki.log" 2>&1
  elif [ ! -d "$pki/identities/worker-$host" ]; then
    "$here/deploy/security/make_pki.sh" add-worker "$pki" "$host" > "$out/pki.log" 2>&1
  fi || { echo "run_local.sh: could not make the PKI in $pki (see $out/pki.log)" >&2; exit 2; }
  export CYCLONEDDS_URI=$CYCLONEDDS_URI,file://$here/deploy/dds/secure.xml UAVMEC_DDS_PKI=$pki
  [ "$signed" -eq 0 ] || export UAVMEC_DDS_GOVERNANCE=$pki/governance_signed.p7s
  as_role() {
    local id=$1
    shift
    [ "$id" != worker ] || id=worker-$host
    export UAVMEC_DDS_IDENTITY=$pki/identities/$id
    exec "$@"
  }
fi

# Validates the config and the overrides once, before anything starts.
# The algorithm is the config's run.algorithm unless --algo overrides it.
"$bin/uavmec_learner" --print-config --config "$config" --episodes "$episodes" --replicas "$replicas" \
  --groups "$groups" --seed "$seed" $async ${sync_lag[@]+"${sync_lag[@]}"} \
  ${algo_flag[@]+"${algo_flag[@]}"} > "$out/config.pbtxt"
run_shape "$out/config.pbtxt" ||
  { echo "run_local.sh: cannot read num_uavs, groups and algorithm from $out/config.pbtxt" >&2; exit 2; }

# pids[i] is the process called names[i], logging to logs[i]; a pid is blanked once reaped.
pids=() names=() logs=()
start_role() {  # start_role NAME LOG ROLE CMD...: CMD in the background as ROLE, stdout+stderr to LOG
  local name=$1 log=$2
  shift 2
  as_role "$@" > "$log" 2>&1 &
  pids+=($!) names+=("$name") logs+=("$log")
}
stop_all() {
  for p in "${pids[@]}"; do [ -n "$p" ] && kill -TERM "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do [ -n "$p" ] && wait "$p" 2>/dev/null || true; done
}
# A worker or the expert that fails leaves the learner waiting for its data for ever (a sync run
# waits for every UAV, and run.stall_timeout_s is off by default), so the launcher stops the run
# and says which process failed, how, and where its log is. One that exits 0 has finished.
check_helpers() {
  local i rc
  for i in "${!pids[@]}"; do
    [ -n "${pids[$i]}" ] && [ "${pids[$i]}" != "$learner" ] || continue
    kill -0 "${pids[$i]}" 2>/dev/null && continue
    set +e
    wait "${pids[$i]}"
    rc=$?
    set -e
    pids[$i]=""
    [ "$rc" -eq 0 ] && continue
    echo
    echo "run_local.sh: the ${names[$i]} exited with code $rc; stopping the run (its log: ${logs[$i]})" >&2
    tail -n 3 "${logs[$i]}" >&2
    stop_all
    echo "partial run in $out" >&2
    exit "$rc"
  done
}
on_interrupt() {
  echo; echo "run_local.sh: stopping every process (the learner checkpoints first)"
  stop_all
  echo "partial run in $out (resume: $bin/uavmec_learner --resume $out --out $out)"
  exit 130
}
trap on_interrupt INT TERM

start_role learner "$out/learner.log" learner "$bin/uavmec_learner" --config "$out/config.pbtxt" \
  --run "$run" --out "$out"
learner=${pids[0]}
if [ "$algo" = dppoil ]; then
  start_role "expert generator" "$out/expert.log" expert "$bin/uavmec_expert" \
    --config "$out/config.pbtxt" --run "$run"
fi
for ((g = 0; g < groups; g++)); do
  for ((u = 0; u < uavs; u++)); do
    start_role "worker of group $g, UAV $u" "$out/worker_g${g}_u${u}.log" worker "$bin/uavmec_worker" \
      --uav "$u" --group "$g" --config "$out/config.pbtxt" --run "$run" --quiet
  done
done
echo "run $run: learner, $([ "$algo" = dppoil ] && echo "expert, ")$((groups * uavs)) workers$([ "$secure" -eq 1 ] && echo ", DDS Security ($([ "$signed" -eq 1 ] && echo signed || echo encrypted), PKI $pki)"); logs in $out"

start=$(date +%s)
while kill -0 "$learner" 2>/dev/null; do
  check_helpers
  line=$(grep -E '^episodes ' "$out/learner.log" 2>/dev/null | tail -n 1 || true)
  printf '\r[%4ds] %s\033[K' $(( $(date +%s) - start )) "${line:-waiting for the first update}"
  sleep 1
done
set +e
wait "$learner"
learner_rc=$?
set -e
echo
stop_all
if [ "$learner_rc" -ne 0 ]; then
  echo "run_local.sh: the learner failed (exit $learner_rc); see $out/learner.log" >&2
  tail -n 5 "$out/learner.log" >&2
  exit "$learner_rc"
fi
wall=$(( $(date +%s) - start ))
echo "training done in ${wall}s"

report_and_figures "$bin" "$out" "$out" "$algo" "$algo, $episodes episodes, $groups group(s) x $uavs UAVs"
