#!/usr/bin/env bash
# The multi-host launcher: one distributed run over the hosts of an inventory file (docs/deploy.md).
#   deploy/run_hosts.sh --inventory FILE [--config F] [--algo A] [--episodes N] [--groups G]
#       [--replicas E] [--seed S] [--async] [--sync-lag 0|1] [--profile lan|unicast|loopback|FILE]
#       [--interface IF] [--peers A,B,...] [--domain D] [--run NAME] [--out DIR] [--host-dir DIR]
#       [--restart-workers] [--restart-delay S] [--quiet-workers] [-- LEARNER-ARGS...]
#   deploy/run_hosts.sh --inventory FILE --stop DIR      (TERM every process of the run in DIR)
# Ships the effective config and the DDS profile to every host, starts the learner, the expert
# (DPPOIL) and the workers, one log each in --out (default runs/RUN), waits for the learner, stops
# the rest, copies the learner's folder back into DIR/learner and exits with the learner's code.
# Ctrl-C stops every process (the learner checkpoints first).
#
# Inventory: one line per host role, '#' starts a comment, words separated by blanks:
#   ROLE [KEY=VALUE ...] PREFIX...
#   learner                     addr=10.0.0.1 ssh uav@10.0.0.1
#   expert                      ssh uav@10.0.0.1
#   workers group=0 uavs=0,1    addr=10.0.0.2 iface=ens4 ssh uav@10.0.0.2
#   workers group=0 uavs=2-3    addr=10.0.0.3 ip netns exec uavmec-h3
# ROLE: learner (exactly one line), expert (at most one; DPPOIL only; default: the learner's
# host), workers (together covering every (group, uav) of the run exactly once).
# KEYS: group=LIST and uavs=LIST (workers; LIST is 0,1 or 0-3 or all; group defaults to 0),
#   iface=IF (UAVMEC_DDS_INTERFACE there; default --interface), addr=A (this host's address:
#   without --peers the addr= values form UAVMEC_DDS_PEERS), bin=DIR (the binaries there; default
#   --bin), dir=DIR (the run's folder there; default --host-dir).
# PREFIX: the words that run a command on that host: 'local', 'ssh [OPTIONS] HOST' (the command
#   goes as one quoted line to the remote POSIX shell), or any command that runs its arguments
#   there ('ip netns exec NS', 'sudo -u uav', 'docker exec -i C'), which gets 'sh -c SCRIPT'.
#   It must pass stdin through (files are shipped on it).
# Each log begins, and each restart continues, with '== run_hosts: NAME pid PID on HOST at TIME'
# (PID: the process on its host) and ends with '== run_hosts: NAME exited RC at TIME'.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
. "$here/deploy/launch_lib.sh"
bin=${UAVMEC_BIN:-$here/build/bin}
inventory="" config=$here/deploy/configs/paper.pbtxt profile=lan iface=${UAVMEC_DDS_INTERFACE:-}
peers=${UAVMEC_DDS_PEERS:-} domain=0 run="" out="" host_dir="" stop_dir=""
restart=no restart_delay=3 quiet_workers=()
learner_flags=()
die() { echo "run_hosts.sh: $*" >&2; exit 2; }
need() { [ $# -ge 2 ] || die "$1 needs a value (see --help)"; }
while [ $# -gt 0 ]; do
  case "$1" in
    --inventory) need "$@"; inventory=$2; shift 2 ;;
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
    --host-dir) need "$@"; host_dir=$2; shift 2 ;;
    --bin) need "$@"; bin=$2; shift 2 ;;
    --restart-workers) restart=yes; shift ;;
    --restart-delay) need "$@"; restart_delay=$2; shift 2 ;;
    --quiet-workers) quiet_workers=(--quiet); shift ;;
    --stop) need "$@"; stop_dir=$2; shift 2 ;;
    --) shift; learner_flags+=("$@"); break ;;
    -h|--help) sed -n '2,31p' "$0"; exit 0 ;;
    *) die "unknown argument '$1' (see --help)" ;;
  esac
done
[ -n "$inventory" ] || die "--inventory FILE is required (see --help)"
[ -f "$inventory" ] || die "inventory $inventory not found"

# One argument for a POSIX shell, single-quoted.
sq() { printf "'%s'" "${1//\'/\'\\\'\'}"; }

# Runs the shell script $2 on the host of inventory line $1 (stdin and stdout pass through).
run_on() {
  local -a pre
  read -r -a pre <<< "${L_prefix[$1]}"
  if [ "${pre[0]}" = local ]; then
    sh -c "$2"
  elif [ "$(basename "${pre[0]}")" = ssh ]; then
    "${pre[@]}" "sh -c $(sq "$2")"
  else
    "${pre[@]}" sh -c "$2"
  fi
}

# "0,2-3" -> "0 2 3"; "all" -> 0..$2-1.
expand_list() {
  local item a b x res=()
  if [ "$1" = all ]; then
    for ((x = 0; x < $2; x++)); do res+=("$x"); done
  else
    IFS=, read -r -a items <<< "$1"
    for item in "${items[@]}"; do
      if [[ $item =~ ^([0-9]+)-([0-9]+)$ ]]; then
        a=${BASH_REMATCH[1]} b=${BASH_REMATCH[2]}
        for ((x = a; x <= b; x++)); do res+=("$x"); done
      elif [[ $item =~ ^[0-9]+$ ]]; then
        res+=("$item")
      else
        return 1
      fi
    done
  fi
  echo "${res[@]}"
}

# --- The inventory --------------------------------------------------------------------------
L_role=() L_group=() L_uavs=() L_iface=() L_addr=() L_bin=() L_dir=() L_prefix=() L_where=()
learner_line="" expert_line="" lineno=0
while IFS= read -r raw || [ -n "$raw" ]; do
  lineno=$((lineno + 1))
  read -r -a w <<< "${raw%%#*}"
  [ ${#w[@]} -gt 0 ] || continue
  i=${#L_role[@]}
  where="$inventory:$lineno"
  case "${w[0]}" in
    learner) [ -z "$learner_line" ] || die "$where: a second learner line"; learner_line=$i ;;
    expert) [ -z "$expert_line" ] || die "$where: a second expert line"; expert_line=$i ;;
    workers) ;;
    *) die "$where: unknown role '${w[0]}' (learner, expert or workers)" ;;
  esac
  L_role+=("${w[0]}") L_group+=(0) L_uavs+=("") L_iface+=("$iface") L_addr+=("") L_bin+=("$bin")
  L_dir+=("") L_where+=("$where")
  k=1
  while [ $k -lt ${#w[@]} ] && [[ ${w[$k]} =~ ^[a-z]+= ]]; do
    key=${w[$k]%%=*} val=${w[$k]#*=}
    case "$key" in
      group|groups) L_group[i]=$val ;;
      uavs) L_uavs[i]=$val ;;
      iface) L_iface[i]=$val ;;
      addr) L_addr[i]=$val ;;
      bin) L_bin[i]=$val ;;
      dir) L_dir[i]=$val ;;
      *) die "$where: unknown key '$key' (group, uavs, iface, addr, bin, dir)" ;;
    esac
    k=$((k + 1))
  done
  [ $k -lt ${#w[@]} ] || die "$where: no command prefix (say 'local', 'ssh HOST', 'ip netns exec NS', ...)"
  L_prefix+=("${w[*]:$k}")
  if [ "${w[0]}" = workers ] && [ -z "${L_uavs[i]}" ]; then die "$where: workers need uavs=LIST"; fi
done < "$inventory"
[ -n "$learner_line" ] || die "$inventory: no learner line"

run=${run:-uavmec-$(date +%Y%m%d-%H%M%S)-$$}
out=${out:-$here/runs/$run}
host_dir=${host_dir:-/var/tmp/uavmec/$run}
for i in "${!L_role[@]}"; do
  L_dir[i]=${L_dir[i]:-$host_dir}
  case "${L_dir[i]}" in /*) ;; *) die "${L_where[i]}: dir=${L_dir[i]} is not an absolute path" ;; esac
done

# --- --stop: TERM what a launcher (killed itself) left running --------------------------------
# The members file lists "NAME LINE" (LINE indexes the inventory's lines as above).
member_pid() { sed -n "s/^== run_hosts: $1 pid \([0-9][0-9]*\) .*/\1/p" "$2/$1.log" 2>/dev/null | tail -n 1; }
if [ -n "$stop_dir" ]; then
  [ -f "$stop_dir/members" ] || die "$stop_dir/members not found (not a run_hosts.sh folder?)"
  touch "$stop_dir/.state/stopping"  # the supervisors of a killed launcher restart nothing more
  while read -r name i; do
    pid=$(member_pid "$name" "$stop_dir")
    [ -n "$pid" ] || continue
    echo "run_hosts.sh: TERM $name (pid $pid, ${L_prefix[$i]})"
    run_on "$i" "kill -TERM $pid 2>/dev/null || true" < /dev/null || true
  done < "$stop_dir/members"
  exit 0
fi

profile_file=$(profile_path "$here" "$profile")
[ -f "$profile_file" ] || die "DDS profile $profile_file not found"
[ -f "$config" ] || die "config $config not found"
if [ -z "$peers" ]; then
  peers=$(peer_list "${L_addr[@]}")
else
  peers=$(IFS=,; peer_list $peers)
fi
if grep -q 'UAVMEC_DDS_PEERS' "$profile_file" && [ -z "$peers" ]; then
  die "profile $profile_file needs peers: give --peers, UAVMEC_DDS_PEERS or addr= on the inventory lines"
fi
mkdir -p "$out"
[ ! -e "$out/members" ] || die "$out already holds a run (members file); pick another --out"
state=$out/.state  # exit codes and the stop flag, for the supervisors
mkdir -p "$state"

# Copies local file $2 to $3 on the host of line $1.
push() { run_on "$1" "mkdir -p $(sq "$(dirname "$3")") && cat > $(sq "$3")" < "$2"; }

# --- Checks on every host, and the effective config -------------------------------------------
for i in "${!L_role[@]}"; do
  case "${L_role[i]}" in learner) b=uavmec_learner ;; expert) b=uavmec_expert ;; *) b=uavmec_worker ;; esac
  run_on "$i" "test -x $(sq "${L_bin[i]}/$b")" < /dev/null ||
    die "${L_where[i]} (${L_prefix[i]}): ${L_bin[i]}/$b is not there or not executable (rc $?)"
done
li=$learner_line
push "$li" "$config" "${L_dir[li]}/input.pbtxt"
# The learner's overrides (--groups, --seed, ...) go into the one config every host reads: workers
# refuse a config whose rollout part (everything but the learner-only sections) differs.
print_config="$(sq "${L_bin[li]}/uavmec_learner") --print-config --config $(sq "${L_dir[li]}/input.pbtxt")"
for f in ${learner_flags[@]+"${learner_flags[@]}"}; do print_config+=" $(sq "$f")"; done
if ! run_on "$li" "$print_config" < /dev/null > "$out/config.pbtxt" 2> "$state/print-config.err"; then
  cat "$state/print-config.err" >&2
  die "the learner refused the config or the flags (above)"
fi
run_shape "$out/config.pbtxt" || die "cannot read num_uavs, groups and algorithm from $out/config.pbtxt"

# Every (group, uav) exactly once.
declare -A owner=()
members=()  # "NAME LINE GROUP UAV"
for i in "${!L_role[@]}"; do
  [ "${L_role[i]}" = workers ] || continue
  gl=$(expand_list "${L_group[i]}" "$groups") || die "${L_where[i]}: bad group=${L_group[i]}"
  ul=$(expand_list "${L_uavs[i]}" "$uavs") || die "${L_where[i]}: bad uavs=${L_uavs[i]}"
  for g in $gl; do
    for u in $ul; do
      [ "$g" -lt "$groups" ] || die "${L_where[i]}: group $g, but the run has $groups group(s)"
      [ "$u" -lt "$uavs" ] || die "${L_where[i]}: uav $u, but the run has $uavs UAVs"
      [ -z "${owner[$g,$u]:-}" ] || die "${L_where[i]}: group $g uav $u is also on ${owner[$g,$u]}"
      owner[$g,$u]=${L_where[i]}
      members+=("worker_g${g}_u${u} $i $g $u")
    done
  done
done
missing=()
for ((g = 0; g < groups; g++)); do
  for ((u = 0; u < uavs; u++)); do [ -n "${owner[$g,$u]:-}" ] || missing+=("g$g/u$u"); done
done
[ ${#missing[@]} -eq 0 ] || die "no workers line covers: ${missing[*]} ($groups group(s) x $uavs UAVs)"
if [ "$algo" = dppoil ]; then
  ei=${expert_line:-$li}
  members=("expert $ei" "${members[@]}")
elif [ -n "$expert_line" ]; then
  echo "run_hosts.sh: $algo needs no expert; ${L_where[expert_line]} is ignored" >&2
fi

# The same build everywhere keeps a sync run bit-reproducible (docs/deploy.md).
ref_sum=$(run_on "$li" "cksum < $(sq "${L_bin[li]}/uavmec_worker") 2>/dev/null || true" < /dev/null)
for i in "${!L_role[@]}"; do
  [ "${L_role[i]}" = workers ] || continue
  s=$(run_on "$i" "cksum < $(sq "${L_bin[i]}/uavmec_worker")" < /dev/null)
  [ "$s" = "$ref_sum" ] || echo "run_hosts.sh: warning: ${L_where[i]}: uavmec_worker differs from the learner host's (another build: not bit-reproducible)" >&2
done

for i in "${!L_role[@]}"; do
  push "$i" "$out/config.pbtxt" "${L_dir[i]}/config.pbtxt"
  push "$i" "$profile_file" "${L_dir[i]}/dds.xml"
done

# The script that starts one process on the host of line $1 (NAME $2, then the command).
member_script() {
  local i=$1 name=$2 d=${L_dir[$1]} s
  shift 2
  s="cd $(sq "$d") && echo \"== run_hosts: $name pid \$\$ on \$(uname -n) at \$(date -u +%Y-%m-%dT%H:%M:%SZ)\""
  s+=" && exec env CYCLONEDDS_URI=$(sq "file://$d/dds.xml")"
  [ -z "${L_iface[i]}" ] || s+=" UAVMEC_DDS_INTERFACE=$(sq "${L_iface[i]}")"
  [ -z "$peers" ] || s+=" UAVMEC_DDS_PEERS=$(sq "$peers")"
  for a in "$@"; do s+=" $(sq "$a")"; done
  printf '%s' "$s"
}

# Runs a member until it exits; with --restart-workers, again after a failure, as the systemd
# units do (Restart=on-failure, but not after exit 3, a config or protocol mismatch that stays
# one, nor 5, a stall past run.stall_timeout_s, which asked it to give up).
supervise() {
  local name=$1 i=$2 script=$3 rc
  while :; do
    rm -f "$state/rc.$name"
    set +e
    run_on "$i" "$script" >> "$out/$name.log" 2>&1 < /dev/null
    rc=$?
    set -e
    echo "$rc" > "$state/rc.$name"
    echo "== run_hosts: $name exited $rc at $(date -u +%Y-%m-%dT%H:%M:%SZ)" >> "$out/$name.log"
    [ ! -e "$state/stopping" ] || return 0
    if [ "$rc" -eq 0 ]; then return 0; fi
    if [ "$restart" != yes ] || [ "$rc" -eq 3 ] || [ "$rc" -eq 5 ] || [ "$rc" -eq 7 ]; then
      echo "run_hosts.sh: $name exited $rc (see $out/$name.log)" >&2
      return 0
    fi
    echo "run_hosts.sh: $name exited $rc; restarting it in ${restart_delay}s" >&2
    sleep "$restart_delay"
    [ ! -e "$state/stopping" ] || return 0
  done
}

sup_pids=()
stop_members() {
  touch "$state/stopping"
  local entry name i pid t
  for entry in "${members[@]}"; do
    read -r name i _ <<< "$entry"
    pid=$(member_pid "$name" "$out")
    [ -z "$pid" ] || run_on "$i" "kill -TERM $pid 2>/dev/null || true" < /dev/null || true
  done
  for ((t = 0; t < 40; t++)); do
    local alive=0
    for pid in ${sup_pids[@]+"${sup_pids[@]}"}; do kill -0 "$pid" 2>/dev/null && alive=1; done
    [ "$alive" = 1 ] || break
    sleep 0.5
  done
  for entry in "${members[@]}"; do
    read -r name i _ <<< "$entry"
    if [ ! -e "$state/rc.$name" ]; then
      pid=$(member_pid "$name" "$out")
      echo "run_hosts.sh: $name did not stop within 20 s; KILL" >&2
      [ -z "$pid" ] || run_on "$i" "kill -KILL $pid 2>/dev/null || true" < /dev/null || true
    fi
  done
  for pid in ${sup_pids[@]+"${sup_pids[@]}"}; do wait "$pid" 2>/dev/null || true; done
}

collect() {
  mkdir -p "$out/learner"
  if [ "${L_dir[li]}/learner" -ef "$out/learner" ]; then return 0; fi
  run_on "$li" "cd $(sq "${L_dir[li]}/learner") && tar -cf - ." < /dev/null | tar -xf - -C "$out/learner" ||
    echo "run_hosts.sh: could not copy ${L_dir[li]}/learner from ${L_prefix[li]}" >&2
}

learner=""
on_interrupt() {
  trap '' INT TERM HUP
  echo; echo "run_hosts.sh: stopping every process (the learner checkpoints first)" >&2
  if [ -n "$learner" ]; then
    pid=$(member_pid learner "$out")
    [ -z "$pid" ] || run_on "$li" "kill -TERM $pid 2>/dev/null || true" < /dev/null || true
    local t
    for ((t = 0; t < 240; t++)); do
      kill -0 "$learner" 2>/dev/null || break
      sleep 0.5
    done
    if kill -0 "$learner" 2>/dev/null; then
      echo "run_hosts.sh: the learner did not stop within 120 s; KILL" >&2
      [ -z "$pid" ] || run_on "$li" "kill -KILL $pid 2>/dev/null || true" < /dev/null || true
    fi
    wait "$learner" 2>/dev/null || true
  fi
  stop_members
  collect
  echo "partial run in $out; the learner's folder is ${L_dir[li]}/learner on ${L_prefix[li]}" >&2
  exit 130
}
trap on_interrupt INT TERM HUP
# Every process gets a process group of its own: a Ctrl-C reaches the launcher alone, which then
# stops each one with SIGTERM on its host (a signal to a local ssh client would not reach the
# remote process, and the learner would not checkpoint).
set -m

printf '%s\n' "learner $li" "${members[@]}" | awk '{print $1, $2}' > "$out/members"
run_on "$li" "$(member_script "$li" learner "${L_bin[li]}/uavmec_learner" --config \
  "${L_dir[li]}/config.pbtxt" --run "$run" --domain "$domain" --out "${L_dir[li]}/learner")" \
  > "$out/learner.log" 2>&1 < /dev/null &
learner=$!
for entry in "${members[@]}"; do
  read -r name i g u <<< "$entry"
  if [ "$name" = expert ]; then
    cmd=("${L_bin[i]}/uavmec_expert" --config "${L_dir[i]}/config.pbtxt" --run "$run" --domain "$domain")
  else
    cmd=("${L_bin[i]}/uavmec_worker" --uav "$u" --group "$g" --config "${L_dir[i]}/config.pbtxt"
      --run "$run" --domain "$domain" ${quiet_workers[@]+"${quiet_workers[@]}"})
  fi
  supervise "$name" "$i" "$(member_script "$i" "$name" "${cmd[@]}")" &
  sup_pids+=($!)
done
echo "run $run on domain $domain ($profile_file): learner, ${#members[@]} other process(es) on" \
  "$(printf '%s\n' "${L_prefix[@]}" | sort -u | wc -l) host(s); logs in $out"

start=$(date +%s) last=0
while kill -0 "$learner" 2>/dev/null; do
  line=$(grep -E '^episodes ' "$out/learner.log" 2>/dev/null | tail -n 1 || true)
  now=$(date +%s)
  if [ -t 1 ]; then
    printf '\r[%4ds] %s\033[K' $((now - start)) "${line:-waiting for the first update}"
  elif [ $((now - last)) -ge 30 ]; then
    echo "[$((now - start))s] ${line:-waiting for the first update}"
    last=$now
  fi
  sleep 1
done
set +e
wait "$learner"
learner_rc=$?
set -e
echo "== run_hosts: learner exited $learner_rc at $(date -u +%Y-%m-%dT%H:%M:%SZ)" >> "$out/learner.log"
[ ! -t 1 ] || echo
trap '' INT TERM HUP
stop_members
collect
if [ "$learner_rc" -ne 0 ]; then
  echo "run_hosts.sh: the learner failed (exit $learner_rc); see $out/learner.log" >&2
  tail -n 5 "$out/learner.log" >&2
  exit "$learner_rc"
fi
echo "training done in $(($(date +%s) - start))s; the learner's folder: $out/learner"
