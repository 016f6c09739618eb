#!/usr/bin/env bash
# deploy/slurm/uavmec.sbatch on a real Slurm cluster that this test makes on this machine and
# takes down again:
#   tests/integration/slurm_test.sh BIN_DIR SOURCE_DIR
# munged on a socket and key of its own, slurmctld and three slurmd (nodes n1-n3) in Slurm's
# multiple-slurmd mode (one host, one port per node, NodeAddr 127.0.0.11-13 so that each node
# has an address of its own for the DDS peer list), all with a slurm.conf in the test's folder
# (SLURM_CONF): nothing in /etc is read or changed. Two jobs of three nodes:
#   finish   a short DPPOIL run to its end: exit 0, the learner finished, the peer list is the
#            nodes' addresses, the learner and the expert on n1 and the workers cyclic over
#            n1-n3, the logs, report.json and the two figures in the job's folder;
#   scancel  a long run cancelled after its first updates: the learner writes its checkpoint on
#            the SIGTERM Slurm sends (a valid one, of the version the learner logged), every
#            process of the run exits, and the job's folder has the learning curve.
# Needs root and Debian's slurm-wlm and munge (deploy/setup.sh installs them): without either it
# fails rather than skips, since it is the only test of the Slurm path. Cleans up its daemons,
# their job steps and its folder on any exit (the folder is kept on failure).
set -euo pipefail
[ $# -ge 2 ] || { echo "usage: $0 BIN_DIR SOURCE_DIR" >&2; exit 2; }
bin=$(cd "$1" && pwd) src=$(cd "$2" && pwd)
fail() { echo "FAIL: $*" >&2; exit 1; }
[ "$(id -u)" -eq 0 ] || fail "needs root to run slurmd and slurmctld (running as uid $(id -u))"
for t in munged slurmctld slurmd sbatch scontrol scancel srun sinfo; do
  command -v "$t" > /dev/null || fail "$t not found: apt-get install slurm-wlm munge (deploy/setup.sh test does)"
done
for b in uavmec_learner uavmec_worker uavmec_expert uavmec_eval uavmec_plot uavmec_checkpoint_hash; do
  [ -x "$bin/$b" ] || fail "$bin/$b missing (build first)"
done

tmp=$(mktemp -d "${TMPDIR:-/tmp}/uavmec-slurm.XXXXXX")
chmod 755 "$tmp"
domain=$((20 + $$ % 200))
port=$((30000 + ($$ % 1000) * 8))  # slurmctld; the nodes' slurmd on port + 1..3
nodes=(n1 n2 n3)
failures=0
export SLURM_CONF=$tmp/slurm.conf

# The daemons run in the foreground as this script's children (-F, -D): their pids are known, and
# they are reaped here rather than left to an init that may not reap.
daemons=()
cleanup() {
  local rc=$? p t
  if [ ${#daemons[@]} -gt 1 ]; then
    scancel --quiet --user=root 2> /dev/null || true
    # Let the cancelled jobs' steps end before their slurmd go (slurmstepd outlives a slurmd).
    for ((t = 0; t < 40; t++)); do
      [ -z "$(squeue -h -o %i 2> /dev/null)" ] && break
      sleep 0.5
    done
  fi
  for p in ${daemons[@]+"${daemons[@]}"}; do kill -TERM "$p" 2> /dev/null || true; done
  for ((t = 0; t < 20; t++)); do
    local alive=0
    for p in ${daemons[@]+"${daemons[@]}"}; do kill -0 "$p" 2> /dev/null && alive=1; done
    [ "$alive" = 1 ] || break
    sleep 0.5
  done
  for p in ${daemons[@]+"${daemons[@]}"}; do kill -KILL "$p" 2> /dev/null || true; done
  for p in ${daemons[@]+"${daemons[@]}"}; do wait "$p" 2> /dev/null || true; done
  if [ "$failures" -eq 0 ] && [ "$rc" -eq 0 ]; then rm -rf "$tmp"; else echo "logs kept in $tmp"; fi
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# --- the cluster ------------------------------------------------------------------------------
mkdir -m 700 "$tmp/munge"
mkdir -p "$tmp/state" "$tmp/log"
dd if=/dev/urandom of="$tmp/munge/munge.key" bs=1024 count=1 status=none
chmod 600 "$tmp/munge/munge.key"
munged --foreground --force --socket="$tmp/munge/socket" --key-file="$tmp/munge/munge.key" \
  --log-file="$tmp/munge/log" --pid-file="$tmp/munge/pid" --seed-file="$tmp/munge/seed" &
daemons+=($!)
for ((t = 0; t < 20; t++)); do [ -S "$tmp/munge/socket" ] && break; sleep 0.25; done
[ -S "$tmp/munge/socket" ] || fail "munged did not start: $(tail -n 3 "$tmp/munge/log" 2> /dev/null)"
host=$(hostname)
{
  cat << EOF
ClusterName=uavmecci$$
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$tmp/munge/socket
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool/%n
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd-%n.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd-%n.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SwitchType=switch/none
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MailProg=/bin/true
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
KillWait=30
EOF
  for k in 1 2 3; do
    echo "NodeName=n$k NodeHostname=$host NodeAddr=127.0.0.1$k Port=$((port + k)) CPUs=$(nproc) State=UNKNOWN"
  done
  echo "PartitionName=ci Nodes=n[1-3] Default=YES MaxTime=INFINITE State=UP OverSubscribe=FORCE"
} > "$SLURM_CONF"
slurmctld -D -i &
daemons+=($!)
for n in "${nodes[@]}"; do
  mkdir -p "$tmp/spool/$n"
  slurmd -D -N "$n" &
  daemons+=($!)
done
for ((t = 0; t < 60; t++)); do
  idle=$(sinfo -h -N -t idle -o %N 2> /dev/null | sort -u | wc -l)
  [ "$idle" -eq 3 ] && break
  sleep 0.5
done
[ "$idle" -eq 3 ] || fail "the three nodes are not idle after 30 s (slurmctld and slurmd -N NAME,"\
  "Slurm's multiple-slurmd mode): $(sinfo -N 2>&1); $(tail -n 5 "$tmp"/log/*.log 2>&1)"
echo "cluster up: $(sinfo -h -o '%P %D %t %N')"

cfg=$tmp/config.pbtxt
# The integration tests' small config: 40 sync versions of one world of 4 UAVs in a few seconds.
cat > "$cfg" << 'EOF'
network { hidden: 32 } gail { expert_buffer_episodes: 8 }
run { replicas: 4 checkpoint_every_updates: 2 peer_timeout_s: 0.5 seed: 7 }
scenario { slots: 10 }
EOF
submit() {  # submit NAME EPISODES [SBATCH-OPTION...]: prints the job id
  local name=$1 episodes=$2
  shift 2
  (cd "$tmp" && UAVMEC_HOME=$src UAVMEC_BIN=$bin sbatch --parsable --nodes=3 "$@" \
    --output="$tmp/$name.out" "$src/deploy/slurm/uavmec.sbatch" --config "$cfg" --algo dppoil \
    --episodes "$episodes" --domain "$domain" --out "$tmp/$name" --eval-episodes 2)
}
job_state() { scontrol show job "$1" 2> /dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p'; }
# Polls every 0.5 s (sbatch --wait backs off to half a minute) until job $1 has ended, its
# processes included (squeue lists it while it is completing), at most $2 s.
wait_job() {
  local t
  for ((t = 0; t < $2 * 2; t++)); do
    [ -z "$(squeue -h -j "$1" -o %t 2> /dev/null)" ] && return 0
    sleep 0.5
  done
}
check() {  # check DESCRIPTION COMMAND...: one PASS/FAIL line
  if "${@:2}"; then echo "PASS: $1"; else echo "FAIL: $1"; failures=$((failures + 1)); fi
}
node_of() { sed -n 's/^== uavmec_slurm: [^ ]* pid [0-9]* on node \([^ ]*\).*/\1/p' "$1" | head -n 1; }

# --- finish: a short run to its report ----------------------------------------------------------
start=$(date +%s)
id=$(submit finish 160)
wait_job "$id" 120
j=$tmp/finish
echo "job finish ($id): $(job_state "$id") in $(($(date +%s) - start)) s"
check "finish: the job completed" [ "$(job_state "$id")" = COMPLETED ]
check "finish: the learner finished" grep -q '"finished": *true' "$j/learner/learner_summary.json"
check "finish: the peer list is the nodes' addresses" \
  grep -q "peers 127.0.0.11,127.0.0.12,127.0.0.13;" "$tmp/finish.out"
check "finish: every process was given those peers" \
  [ "$(grep -l '^== uavmec_slurm: DDS peers 127.0.0.11,127.0.0.12,127.0.0.13 interface lo' "$j"/*.log | wc -l)" -eq 6 ]
check "finish: learner and expert on n1" \
  [ "$(node_of "$j/learner.log") $(node_of "$j/expert.log")" = "n1 n1" ]
placed=""
for u in 0 1 2 3; do placed+="$(node_of "$j/worker_g0_u$u.log") "; done
check "finish: workers cyclic over the nodes ($placed)" [ "$placed" = "n1 n2 n3 n1 " ]
for f in report.json learning_curve.svg trajectories.svg learner/latest.ckpt learner/metrics.csv config.pbtxt dds.xml; do
  check "finish: $f in the job's folder" [ -s "$j/$f" ]
done
check "finish: the report holds the evaluation" grep -q '"episodes"' "$j/report.json"
check "finish: the expert filled the learner's buffer" grep -q "done after 8 episodes" "$j/expert.log"
for u in 0 1 2 3; do
  check "finish: worker $u joined the learner" grep -q "joined learner" "$j/worker_g0_u$u.log"
  check "finish: worker $u ended with the run, not on a signal" \
    bash -c "! grep -q 'stopped by signal' $j/worker_g0_u$u.log"
done
[ "$failures" -eq 0 ] || { cat "$tmp/finish.out"; tail -n 5 "$j"/*.log; }

# --- scancel: a long run stopped with a checkpoint ---------------------------------------------
id=$(submit cancel 1000000)
j=$tmp/cancel
for ((t = 0; t < 120; t++)); do
  rows=$(grep -c '^episodes ' "$j/learner.log" 2> /dev/null || true)
  [ "${rows:-0}" -ge 2 ] && break
  sleep 0.5
done
check "cancel: the run trains before the scancel" grep -q '^episodes ' "$j/learner.log"
scancel "$id"
wait_job "$id" 60
echo "job cancel ($id): $(job_state "$id")"
check "cancel: the job is CANCELLED" [ "$(job_state "$id")" = CANCELLED ]
stopped=$(grep -o 'stopped by signal at [0-9]* episodes, version [0-9]*' "$j/learner.log" || true)
check "cancel: the learner checkpointed on the SIGTERM ($stopped)" [ -n "$stopped" ]
check "cancel: latest.ckpt is a valid checkpoint" "$bin/uavmec_checkpoint_hash" "$j/learner/latest.ckpt"
check "cancel: the summary beside it has the version the learner logged" \
  grep -q "\"version\": *${stopped##* }," "$j/learner/learner_summary.json"
check "cancel: the job's script waited for the learner" grep -q "uavmec.sbatch: learner exited" "$tmp/cancel.out"
check "cancel: the learning curve of the stopped run" [ -s "$j/learning_curve.svg" ]
sleep 1
left=$(pgrep -f -- "--run uavmec-slurm-$id" || true)
check "cancel: no process of the run is left" [ -z "$left" ]
# The expert had filled the learner's buffer (8 episodes) and gone before the cancel.
check "cancel: the expert was done before" grep -q "done after 8 episodes" "$j/expert.log"
for u in 0 1 2 3; do
  check "cancel: worker $u stopped by the signal" grep -q "stopped by signal" "$j/worker_g0_u$u.log"
done
[ "$failures" -eq 0 ] || { cat "$tmp/cancel.out"; tail -n 5 "$j"/*.log; }
echo "slurm_test: $failures failure(s) in $(($(date +%s) - start)) s"
exit "$failures"
