#!/usr/bin/env bash
# Multi-host runs over network-namespace hosts, driven by deploy/run_hosts.sh.
#   tests/integration/multihost_test.sh BIN_DIR SOURCE_DIR [SCENARIO...]
# Three hosts (namespaces uavmec-PID-h1..h3 on 10.99.0.1-3/24) joined by a bridge that lives in
# a fourth namespace (uavmec-PID-sw), so nothing is configured in the root namespace and no packet
# leaves these namespaces and loopback. The learner and the expert (DPPOIL) run on h1, uav 0 and
# 1 on h2, uav 2 and 3 on h3. Scenarios (default: all, in this order):
#   lan        fault-free sync run on deploy/dds/lan.xml: final weights hash == the loopback run's
#   unicast    the same on deploy/dds/unicast_peers.xml, peers from UAVMEC_DDS_PEERS
#   cut2       h3's switch port down for 2 s right after one of its batches, then up
#   cut60      the same for 60 s
#   kill       kill -9 of h3's workers after a batch, restarted 3 s later by run_hosts.sh
# Every run must finish: the launcher (the learner) exits 0 and learner_summary.json says
# finished. One PASS/FAIL line per scenario; the exit code is the number of failures. Needs root
# (CI runs as root): without it, it fails rather than skips, since it is the only test of the
# multi-host path. Cleans up the namespaces, and the processes in them, on any exit.
set -euo pipefail
[ $# -ge 2 ] || { echo "usage: $0 BIN_DIR SOURCE_DIR [SCENARIO...]" >&2; exit 2; }
bin=$(cd "$1" && pwd) src=$(cd "$2" && pwd)
shift 2
scenarios=("$@")
[ ${#scenarios[@]} -gt 0 ] || scenarios=(lan unicast cut2 cut60 kill)
for b in uavmec_learner uavmec_worker uavmec_expert uavmec_checkpoint_hash; do
  [ -x "$bin/$b" ] || { echo "FAIL: $bin/$b missing (build first)" >&2; exit 1; }
done

tag=uavmec-$$
domain=$((20 + $$ % 200))
tmp=$(mktemp -d "${TMPDIR:-/tmp}/uavmec-multihost.XXXXXX")
ns=() launchers=()
failures=0

cleanup() {
  local rc=$? n p
  # A launcher stops its own processes on TERM (the loopback run's live outside the namespaces).
  for p in ${launchers[@]+"${launchers[@]}"}; do kill -TERM "$p" 2>/dev/null || true; done
  for p in ${launchers[@]+"${launchers[@]}"}; do wait "$p" 2>/dev/null || true; done
  for n in ${ns[@]+"${ns[@]}"}; do
    # A namespace lives on while a process is in it: end ours first (by pid, as listed by ip).
    for p in $(ip netns pids "$n" 2>/dev/null); do kill -KILL "$p" 2>/dev/null || true; done
    ip netns del "$n" 2>/dev/null || true
  done
  if [ "$failures" -eq 0 ] && [ "$rc" -eq 0 ]; then rm -rf "$tmp"; else echo "logs kept in $tmp"; fi
}
trap cleanup EXIT
trap 'exit 130' INT TERM

fail_setup() { echo "FAIL: cannot build the namespace hosts ($*): needs root (CAP_NET_ADMIN, CAP_SYS_ADMIN)" >&2; exit 1; }
[ "$(id -u)" -eq 0 ] || fail_setup "running as uid $(id -u)"
sw=$tag-sw
ip netns add "$sw" || fail_setup "ip netns add $sw"
ns+=("$sw")
ip -n "$sw" link set lo up
ip -n "$sw" link add br0 type bridge || fail_setup "bridge in $sw"
ip -n "$sw" link set br0 up
for k in 1 2 3; do
  h=$tag-h$k
  ip netns add "$h" || fail_setup "ip netns add $h"
  ns+=("$h")
  ip -n "$h" link set lo up
  ip -n "$h" link add eth0 type veth peer name "h$k" netns "$sw" || fail_setup "veth to $h"
  ip -n "$sw" link set "h$k" master br0
  ip -n "$sw" link set "h$k" up
  ip -n "$h" addr add "10.99.0.$k/24" dev eth0
  ip -n "$h" link set eth0 up
done

cfg=$tmp/config.pbtxt
# The integration tests' small config (tests/integration/integration_test.cc kSmall): 40 versions
# of one world of 4 UAVs in a few seconds, long enough for a fault after batch 3 to land mid-run.
cat > "$cfg" <<'EOF'
network { hidden: 32 } gail { expert_buffer_episodes: 8 }
run { replicas: 4 checkpoint_every_updates: 2 peer_timeout_s: 0.5 episodes: 160 seed: 7 }
scenario { slots: 10 }
EOF
batches=40

netns_inventory() {
  cat <<EOF
learner                  addr=10.99.0.1 dir=$1/h1 ip netns exec $tag-h1
expert                   dir=$1/h1 ip netns exec $tag-h1
workers group=0 uavs=0,1 addr=10.99.0.2 dir=$1/h2 ip netns exec $tag-h2
workers group=0 uavs=2,3 addr=10.99.0.3 dir=$1/h3 ip netns exec $tag-h3
EOF
}

# Starts run_hosts.sh for scenario $1 (a folder under $tmp) on inventory $2 and profile $3 in the
# background; more launcher flags follow. Sets $launcher.
start_run() {
  local name=$1 d=$tmp/$1 inv=$2 profile=$3
  shift 3
  mkdir -p "$d"
  timeout -s TERM "$timeout_s" bash "$src/deploy/run_hosts.sh" --inventory "$inv" --bin "$bin" \
    --config "$cfg" --algo dppoil --profile "$profile" --interface eth0 --domain "$domain" \
    --run "mh-$name-$$" --out "$d/out" "$@" > "$d/launcher.log" 2>&1 &
  launcher=$!
  launchers+=("$launcher")
}

# Waits for the launcher of scenario $1; sets $why to "" if the run finished (exit 0 and the
# summary says finished), else to why not.
finish_run() {
  local d=$tmp/$1 rc
  set +e
  wait "$launcher"
  rc=$?
  set -e
  why=""
  if [ "$rc" -eq 124 ]; then
    why="no finish within ${timeout_s} s (timeout)"
  elif [ "$rc" -ne 0 ]; then
    why="launcher/learner exit $rc"
  elif ! grep -Eq '"finished": ?true' "$d/out/learner/learner_summary.json" 2>/dev/null; then
    why="learner_summary.json does not say finished"
  fi
}

hash_of() { "$bin/uavmec_checkpoint_hash" "$1" 2>/dev/null || echo "none"; }
batches_of() {
  local n
  n=$(grep -cE 'info: batch [0-9]+: ' "$1" 2>/dev/null) || true
  echo "${n:-0}"
}
# The last exit code run_hosts.sh logged for process $2 of scenario $1, "?" if none.
rc_of() {
  local rc
  rc=$(sed -n "s/^== run_hosts: $2 exited \([0-9]*\) .*/\1/p" "$tmp/$1/out/$2.log" 2>/dev/null | tail -n 1)
  echo "${rc:-?}"
}

# Runs the command after $2 as soon as h3's uav 2 worker of scenario $1 logs batch $2 (tail -F
# follows the log as it grows; batches take tens of ms here, so the fault lands within one or two
# of the batch). Returns non-zero if that line never came.
wait_for_batch() {
  local log=$tmp/$1/out/worker_g0_u2.log batch=$2 fd tailpid line found=1 t
  shift 2
  # tail -F looks for a missing file only once a second.
  for ((t = 0; t < 3000; t++)); do
    [ ! -e "$log" ] || break
    sleep 0.02
  done
  exec {fd}< <(tail -n +1 -F "$log" 2> /dev/null)
  tailpid=$!
  while IFS= read -r -t 60 -u "$fd" line; do
    if [[ $line == *"info: batch $batch: "* ]]; then
      "$@"
      found=0
      break
    fi
  done
  kill "$tailpid" 2> /dev/null || true
  exec {fd}<&-
  return "$found"
}

kill_h3_workers() {
  local u pid
  for u in 2 3; do
    pid=$(sed -n "s/^== run_hosts: worker_g0_u$u pid \([0-9]*\) .*/\1/p" "$tmp/kill/out/worker_g0_u$u.log" | tail -n 1)
    ip netns exec "$tag-h3" kill -KILL "$pid" || killed="no worker_g0_u$u (pid '$pid') to kill"
  done
}

report() {
  local name=$1 why=$2 secs=$3 info=$4
  if [ -z "$why" ]; then
    echo "PASS $name (${secs}s)${info:+: $info}"
  else
    echo "FAIL $name (${secs}s): $why${info:+; $info}"
    failures=$((failures + 1))
    local d=$tmp/${name%% *}/out f
    if [ -d "$d" ]; then
      echo "  --- last lines of the logs in $d"
      for f in "$d"/*.log; do echo "  [$(basename "$f")] $(tail -n 2 "$f" | tr '\n' ' ' | cut -c1-300)"; done
    fi
  fi
}

# The reference: the same config and seed on one host over loopback, and in process.
mkdir -p "$tmp/loopback"
cat > "$tmp/loopback/inventory" <<EOF
learner            dir=$tmp/loopback/host local
workers uavs=all   dir=$tmp/loopback/host local
EOF
timeout_s=90
t0=$(date +%s)
start_run loopback "$tmp/loopback/inventory" loopback
finish_run loopback
"$bin/uavmec_learner" --inprocess --quiet --config "$cfg" --algo dppoil --out "$tmp/inprocess" \
  > "$tmp/inprocess.log" 2>&1 || why="in-process learner failed"
ref=$(hash_of "$tmp/loopback/out/learner/latest.ckpt")
inproc=$(hash_of "$tmp/inprocess/latest.ckpt")
[ -n "$why" ] || [ "$ref" = "$inproc" ] || why="loopback hash $ref != in-process $inproc"
report "loopback reference" "$why" $(($(date +%s) - t0)) "hash $ref"
[ -z "$why" ] || { echo "FAIL: no reference; stopping"; exit 1; }

for sc in "${scenarios[@]}"; do
  t0=$(date +%s)
  inv=$tmp/$sc/inventory
  mkdir -p "$tmp/$sc"
  netns_inventory "$tmp/$sc" > "$inv"
  info=""
  case "$sc" in
    lan|unicast)
      timeout_s=90
      start_run "$sc" "$inv" "$([ "$sc" = lan ] && echo lan || echo unicast)"
      finish_run "$sc"
      h=$(hash_of "$tmp/$sc/out/learner/latest.ckpt")
      [ -n "$why" ] || [ "$h" = "$ref" ] || why="weights hash $h != loopback $ref"
      info="hash $h"
      name="$sc (fault-free sync run, $([ "$sc" = lan ] && echo "lan.xml, multicast spdp" || echo "unicast_peers.xml"))"
      ;;
    cut2|cut60)
      secs=${sc#cut}
      timeout_s=$((secs + 90))
      start_run "$sc" "$inv" lan
      if wait_for_batch "$sc" 3 ip -n "$sw" link set h3 down; then
        at=$(batches_of "$tmp/$sc/out/worker_g0_u2.log")
        sleep "$secs"
        ip -n "$sw" link set h3 up
        finish_run "$sc"
        info="cut at uav 2's batch $at of $batches; h3 workers exited $(rc_of "$sc" worker_g0_u2),$(rc_of "$sc" worker_g0_u3)"
        [ -n "$why" ] || [ "$at" -lt "$batches" ] || why="the cut came after the last batch (timing)"
      else
        finish_run "$sc"
        why="uav 2 never logged batch 3 ($why)"
      fi
      name="$sc (h3 cut off for ${secs} s right after a batch)"
      ;;
    kill)
      timeout_s=90
      start_run "$sc" "$inv" unicast --restart-workers --restart-delay 3
      killed=""
      if wait_for_batch "$sc" 3 kill_h3_workers; then
        at=$(batches_of "$tmp/$sc/out/worker_g0_u2.log")
        finish_run "$sc"
        starts=$(grep -c '^== run_hosts: worker_g0_u2 pid ' "$tmp/$sc/out/worker_g0_u2.log" || true)
        info="killed at uav 2's batch $at of $batches; uav 2 started $starts times"
        [ -n "$why" ] || [ -z "$killed" ] || why=$killed
        [ -n "$why" ] || [ "$starts" -ge 2 ] || why="the killed worker was not restarted"
        [ -n "$why" ] || [ "$at" -lt "$batches" ] || why="the kill came after the last batch (timing)"
      else
        finish_run "$sc"
        why="uav 2 never logged batch 3 ($why)"
      fi
      name="$sc (kill -9 of h3's workers, restarted after 3 s, unicast_peers.xml)"
      ;;
    *) echo "unknown scenario $sc (lan, unicast, cut2, cut60, kill)" >&2; exit 2 ;;
  esac
  report "$name" "$why" $(($(date +%s) - t0)) "$info"
done
echo "$failures scenario(s) failed"
exit "$failures"
