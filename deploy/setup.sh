#!/usr/bin/env bash
# One entry point for a fresh Debian 12 machine (run as root, or with sudo available):
#   deploy/setup.sh run   [extra args]  install, build, and run the main job
#   deploy/setup.sh test                install, build, and pass the tests (Release, then ASan+UBSan)
#   deploy/setup.sh build               install and build only
# Idempotent: packages already present are skipped by apt, builds are incremental.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$here"
jobs=${UAVMEC_JOBS:-2}

packages=(cmake ninja-build g++ pkg-config
  libeigen3-dev cyclonedds-dev cyclonedds-tools libprotobuf-dev protobuf-compiler
  libspdlog-dev libcli11-dev libboost-math-dev libgtest-dev libgmock-dev libbenchmark-dev
  nlohmann-json3-dev zlib1g-dev clang-format procps
  librsvg2-bin fonts-dejavu-core  # rsvg-convert and a font for reproduce.sh's PNG figures
  iproute2  # ip netns: multihost_test's hosts (and run_hosts.sh inventories of namespaces)
  openssl tshark  # deploy/security/make_pki.sh; security_test's capture of a secure run
  slurm-wlm munge  # slurm_test's cluster of one host for deploy/slurm/uavmec.sbatch
  libfastrtps-dev fastddsgen default-jre-headless)  # tests/interop: a Fast DDS reader of a run

install_packages() {
  local missing=()
  for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  local sudo=""
  [ "$(id -u)" -ne 0 ] && sudo=sudo
  echo "installing: ${missing[*]}"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

build() {  # build DIR BUILD_TYPE [cmake options]
  local dir=$1 type=$2
  shift 2
  cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE="$type" "$@" >/dev/null
  cmake --build "$dir" -j "$jobs"
}

cmd=${1:-}
shift || true
case "$cmd" in
  build)
    install_packages
    build build Release
    ;;
  run)
    install_packages
    build build Release
    exec deploy/main_job.sh "$@"
    ;;
  test)
    install_packages
    build build Release
    # The Release tests leave most of both cores idle (they wait on DDS, timeouts and link cuts:
    # ~30% CPU), so the sanitizer build runs beside them at idle priority, taking only what the
    # tests leave; its log goes to a file so the tests' output stays readable.
    sanitize_log=build-sanitize.log
    (
      renice -n 19 -p "$BASHPID" >/dev/null
      chrt --idle -p 0 "$BASHPID" 2>/dev/null || true  # nice alone where SCHED_IDLE is refused
      build build-sanitize Sanitize -DUAVMEC_BUILD_BENCHMARKS=OFF -DUAVMEC_BUILD_SLOW_TESTS=OFF
    ) >"$sanitize_log" 2>&1 &
    sanitize_build=$!
    release_rc=0
    # A failed test runs once more (--repeat until-pass:2): a few integration tests time DDS runs
    # against wall-clock stalls and can miss on a loaded machine (tests/README.md names them);
    # a real failure fails twice.
    (cd build && ctest --output-on-failure -j "$jobs" --timeout 600 --repeat until-pass:2) ||
      release_rc=$?
    sanitize_rc=0
    wait "$sanitize_build" || sanitize_rc=$?
    if [ "$sanitize_rc" -ne 0 ]; then
      echo "the sanitizer build failed (exit $sanitize_rc); the end of $sanitize_log:" >&2
      tail -n 40 "$sanitize_log" >&2
      exit "$sanitize_rc"
    fi
    [ "$release_rc" -eq 0 ] || exit "$release_rc"
    # The sanitizer pass skips the tests labelled slow (the learning smoke test learns the same
    # thing 10x slower; the security runs test the PKI and Cyclone's plugins, not our code; its
    # build leaves out the binaries that hold nothing else, UAVMEC_BUILD_SLOW_TESTS) and
    # the network-namespace test (3 minutes of link cuts whose processes run the code paths
    # that fault_test already runs under the sanitizers on loopback).
    (cd build-sanitize && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
      ctest --output-on-failure -j "$jobs" --timeout 900 -LE "slow|netns" --repeat until-pass:2)
    ;;
  *)
    echo "usage: deploy/setup.sh run|test|build" >&2
    exit 2
    ;;
esac
