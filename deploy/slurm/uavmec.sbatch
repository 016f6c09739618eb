#!/usr/bin/env bash
#SBATCH --job-name=uavmec
#SBATCH --nodes=2
#SBATCH --time=04:00:00
#SBATCH --output=uavmec-%j.out
# A distributed uavmec run as one Slurm job (docs/deploy.md, "Starting a run as a Slurm job"):
#   sbatch [SBATCH-OPTIONS] deploy/slurm/uavmec.sbatch [--config F] [--algo A] [--episodes N]
#       [--groups G] [--replicas E] [--seed S] [--async] [--sync-lag 0|1]
#       [--profile unicast|lan|loopback|FILE] [--interface IF] [--peers A,B,...] [--domain D]
#       [--run NAME] [--out DIR] [--eval-episodes N] [--resume DIR] [-- LEARNER-ARGS...]
# Submitted from the source tree (or with UAVMEC_HOME=/path/to/it exported), which every node
# sees at the same path (a shared file system), as it sees the job's folder --out (default
# $SLURM_SUBMIT_DIR/runs/slurm-JOBID). Three srun steps, one per role: the learner and (DPPOIL)
# the expert on the allocation's first node, the G x N workers in one --multi-prog step spread
# cyclically over all its nodes. DDS discovery is unicast by default: the peers are the NodeAddr
# of every node of $SLURM_JOB_NODELIST (--peers overrides; --profile lan uses multicast), each
# node's interface the one that routes to the others (--interface overrides). Logs
# (learner.log, expert.log, worker_gG_uU.log), the effective config and the DDS profile go into
# the job's folder, the learner's checkpoints and metrics into its learner/, and after training
# the evaluation report (report.json) and the figures (learning_curve.svg, trajectories.svg).
# scancel, or the time limit, has Slurm send SIGTERM to every task: the learner writes
# learner/latest.ckpt and exits, the others exit, and this script (trapping it) waits for them
# and draws the learning curve; the report of a stopped run is one uavmec_eval away (printed).
# --resume DIR continues the learner of DIR/latest.ckpt (give --config OLD/config.pbtxt, the
# stopped job's effective config, for the workers). LEARNER-ARGS, like the flags above, go into
# the effective config (uavmec_learner --print-config) that every process reads.
# Exit code: the learner's (0 also after a scancel that checkpointed), 2 for bad arguments.
set -euo pipefail
die() { echo "uavmec.sbatch: $*" >&2; exit 2; }
for a in "$@"; do
  case "$a" in -h | --help) sed -n '6,27p' "$0"; exit 0 ;; --) break ;; esac
done
[ -n "${SLURM_JOB_ID:-}" ] || die "not in a Slurm job: submit it with sbatch (docs/deploy.md, \"Starting a run as a Slurm job\")"
here=${UAVMEC_HOME:-${SLURM_SUBMIT_DIR:-$PWD}}
[ -f "$here/deploy/launch_lib.sh" ] ||
  die "$here is not a uavmec source tree: submit from it or export UAVMEC_HOME=/path/to/it"
. "$here/deploy/launch_lib.sh"
bin=${UAVMEC_BIN:-$here/build/bin}
config=$here/deploy/configs/paper.pbtxt profile=unicast iface=${UAVMEC_DDS_INTERFACE:-}
peers=${UAVMEC_DDS_PEERS:-} domain=0 run="" out="" eval_episodes=20 resume=()
learner_flags=()
need() { [ $# -ge 2 ] || die "$1 needs a value"; }
while [ $# -gt 0 ]; do
  case "$1" in
    --config) need "$@"; config=$2; shift 2 ;;
    --algo|--episodes|--groups|--replicas|--seed|--sync-lag)
      need "$@"; learner_flags+=("$1" "$2"); shift 2 ;;
    --async) learner_flags+=(--async); shift ;;
    --profile) need "$@"; profile=$2; shift 2 ;;
    --interface) need "$@"; iface=$2; shift 2 ;;
    --peers) need "$@"; peers=$2; shift 2 ;;
    --domain) need "$@"; domain=$2; shift 2 ;;
    --run) need "$@"; run=$2; shift 2 ;;
    --out) need "$@"; out=$2; shift 2 ;;
    --eval-episodes) need "$@"; eval_episodes=$2; shift 2 ;;
    --resume) need "$@"; resume=(--resume "$2"); shift 2 ;;
    --) shift; learner_flags+=("$@"); break ;;
    *) die "unknown argument '$1' (see --help)" ;;
  esac
done
for b in uavmec_learner uavmec_worker uavmec_expert uavmec_eval uavmec_plot; do
  [ -x "$bin/$b" ] || die "$bin/$b missing: build the tree first (deploy/setup.sh build)"
done
[ -f "$config" ] || die "config $config not found"
profile_file=$(profile_path "$here" "$profile")
[ -f "$profile_file" ] || die "DDS profile $profile_file not found"
run=${run:-uavmec-slurm-$SLURM_JOB_ID}
out=${out:-${SLURM_SUBMIT_DIR:-$PWD}/runs/slurm-$SLURM_JOB_ID}
mkdir -p "$out"
case "$out$bin$here" in *[[:space:]]*) die "paths with blanks do not go through srun --multi-prog: $out" ;; esac
out=$(cd "$out" && pwd)

# The allocation's nodes, and the address DDS reaches each by: its NodeAddr (the name itself
# unless slurm.conf says otherwise).
mapfile -t nodes < <(scontrol show hostnames "$SLURM_JOB_NODELIST")
[ ${#nodes[@]} -gt 0 ] || die "no nodes in SLURM_JOB_NODELIST='$SLURM_JOB_NODELIST'"
if [ -z "$peers" ]; then
  addrs=()
  for n in "${nodes[@]}"; do
    a=$(scontrol show node -o "$n" | sed -n 's/.*NodeAddr=\([^ ]*\).*/\1/p')
    addrs+=("${a:-$n}")
  done
  peers=$(peer_list "${addrs[@]}")
else
  peers=$(IFS=,; peer_list $peers)
fi

"$bin/uavmec_learner" --print-config --config "$config" ${learner_flags[@]+"${learner_flags[@]}"} \
  > "$out/config.pbtxt" 2> "$out/print-config.err" ||
  { cat "$out/print-config.err" >&2; die "the learner refused the config or the flags (above)"; }
run_shape "$out/config.pbtxt" || die "cannot read num_uavs, groups and algorithm from $out/config.pbtxt"
cp "$profile_file" "$out/dds.xml"
export CYCLONEDDS_URI=file://$out/dds.xml UAVMEC_DDS_PEERS=$peers
[ -z "$iface" ] || export UAVMEC_DDS_INTERFACE=$iface
workers=$((groups * uavs))
echo "uavmec.sbatch: job $SLURM_JOB_ID, run $run on domain $domain, nodes ${nodes[*]}," \
  "DDS $(basename "$profile_file") peers $peers; $algo, $workers workers; folder $out"

learner="" helpers=() helper_names=()
# scancel (or the time limit) TERMs every task and this script alike: wait for the learner's
# checkpoint and the others' exit, within Slurm's KillWait.
on_term() {
  trap '' TERM INT
  echo "uavmec.sbatch: stopped; waiting for the learner's checkpoint and the other steps"
  local rc=0 p
  [ -z "$learner" ] || wait "$learner" || rc=$?
  for p in ${helpers[@]+"${helpers[@]}"}; do wait "$p" 2> /dev/null || true; done
  if [ -f "$out/learner/metrics.csv" ]; then
    "$bin/uavmec_plot" --metrics "$out/learner/metrics.csv=$algo" --out "$out/learning_curve.svg" \
      --title "$algo (job $SLURM_JOB_ID, stopped)" || true
  fi
  echo "uavmec.sbatch: learner exited $rc; checkpoint $out/learner/latest.ckpt"
  echo "  resume: sbatch ... deploy/slurm/uavmec.sbatch --config $out/config.pbtxt --resume $out/learner"
  echo "  report: $bin/uavmec_eval --checkpoint $out/learner/latest.ckpt --out $out/report.json"
  exit "$rc"
}
trap on_term TERM INT

# --overlap: the steps share the allocation's CPUs (the learner's node also runs the expert and
# workers); --overcommit: more workers than CPUs is fine, they mostly wait on DDS.
role=$here/deploy/slurm/role.sh
step=(srun --overlap --overcommit --kill-on-bad-exit=0 --export=ALL)
"${step[@]}" --job-name=learner --nodes=1 --ntasks=1 --nodelist="${nodes[0]}" \
  bash "$role" learner "$out/learner.log" "$bin/uavmec_learner" --config "$out/config.pbtxt" \
  --run "$run" --domain "$domain" --out "$out/learner" ${resume[@]+"${resume[@]}"} &
learner=$!
if [ "$algo" = dppoil ]; then
  "${step[@]}" --job-name=expert --nodes=1 --ntasks=1 --nodelist="${nodes[0]}" \
    bash "$role" expert "$out/expert.log" "$bin/uavmec_expert" --config "$out/config.pbtxt" \
    --run "$run" --domain "$domain" &
  helpers+=($!) helper_names+=(expert)
fi
: > "$out/workers.conf"
for ((g = 0; g < groups; g++)); do
  for ((u = 0; u < uavs; u++)); do
    echo "$((g * uavs + u)) bash $role worker_g${g}_u${u} $out/worker_g${g}_u${u}.log" \
      "$bin/uavmec_worker --uav $u --group $g --config $out/config.pbtxt --run $run" \
      "--domain $domain --quiet" >> "$out/workers.conf"
  done
done
worker_nodes=$((workers < ${#nodes[@]} ? workers : ${#nodes[@]}))
"${step[@]}" --job-name=workers --ntasks="$workers" --nodes="$worker_nodes" \
  --distribution=cyclic --multi-prog "$out/workers.conf" &
helpers+=($!) helper_names+=(workers)


# A helper step that fails would leave the learner waiting for its data (sync runs wait for
# every UAV): stop the run, the learner checkpointing, and fail the job.
done_helpers=()
while kill -0 "$learner" 2> /dev/null; do
  for i in "${!helpers[@]}"; do
    [ -z "${done_helpers[i]:-}" ] || continue
    kill -0 "${helpers[i]}" 2> /dev/null && continue
    rc=0
    wait "${helpers[i]}" || rc=$?
    done_helpers[i]=$rc
    if [ "$rc" -ne 0 ] && kill -0 "$learner" 2> /dev/null; then
      echo "uavmec.sbatch: the ${helper_names[i]} step exited $rc; stopping the learner (logs in $out)" >&2
      kill -TERM "$learner" 2> /dev/null || true
    fi
  done
  sleep 1 & wait $! || true
done
trap - TERM INT
rc=0
wait "$learner" || rc=$?
echo "== uavmec_slurm: learner step exited $rc at $(date -u +%Y-%m-%dT%H:%M:%SZ)" | tee -a "$out/learner.log"
# Finished, the learner says so in its status and the workers and the expert exit on their own.
for i in "${!helpers[@]}"; do
  [ -z "${done_helpers[i]:-}" ] || continue
  for ((t = 0; t < 30; t++)); do kill -0 "${helpers[i]}" 2> /dev/null || break; sleep 1; done
  kill -TERM "${helpers[i]}" 2> /dev/null || true
  wait "${helpers[i]}" 2> /dev/null || true
done
for i in "${!done_helpers[@]}"; do
  [ "${done_helpers[i]}" -eq 0 ] || { echo "uavmec.sbatch: the ${helper_names[i]} step failed" >&2; rc=1; }
done
[ "$rc" -eq 0 ] || { echo "uavmec.sbatch: the run failed (exit $rc); logs in $out" >&2; exit "$rc"; }
echo "== uavmec_slurm: every step ended at $(date -u +%Y-%m-%dT%H:%M:%SZ)"
report_and_figures "$bin" "$out/learner" "$out" "$algo" \
  "$algo, job $SLURM_JOB_ID, $groups group(s) x $uavs UAVs on ${#nodes[@]} node(s)" "$eval_episodes"
echo "uavmec.sbatch: done; job folder $out"
