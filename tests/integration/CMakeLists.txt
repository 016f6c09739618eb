# Programs the tests run beside ours: missing ones fail here, naming their Debian package, rather
# than as a test failure far from the cause (deploy/setup.sh installs them).
find_program(UAVMEC_RSVG_CONVERT rsvg-convert)
find_program(UAVMEC_IP ip)
if(NOT UAVMEC_RSVG_CONVERT OR NOT UAVMEC_IP)
  message(FATAL_ERROR "the integration tests need rsvg-convert (package librsvg2-bin) and ip "
                      "(package iproute2); deploy/setup.sh installs them")
endif()

# Real processes over real DDS (loopback profile). Each test starts its own learner and workers.
uavmec_add_test(integration_test SOURCES integration_test.cc
                LIBS uavmec_learner_lib nlohmann_json::nlohmann_json LABELS "integration;dds"
                TIMEOUT 150)
target_compile_definitions(integration_test PRIVATE UAVMEC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           UAVMEC_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
add_dependencies(integration_test uavmec_learner uavmec_worker uavmec_expert)

# The forbidden arrows of docs/architecture.md, on every product file's includes.
add_test(NAME module_layers_test
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/module_layers_test.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(module_layers_test PROPERTIES LABELS "unit" TIMEOUT 60)

# The learner's RunDriver through both feeds: the in-process worlds and DDS with real workers.
uavmec_add_test(run_driver_test SOURCES run_driver_test.cc
                LIBS uavmec_learner_lib nlohmann_json::nlohmann_json LABELS "integration;dds"
                TIMEOUT 150)
target_compile_definitions(run_driver_test PRIVATE UAVMEC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           UAVMEC_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
add_dependencies(run_driver_test uavmec_worker)

# deploy/reproduce.sh on tiny budgets, in process (no DDS). Two runs of the script: ~115 s under
# the sanitizers on a 2-core AVX2 machine with nothing else running.
uavmec_add_test(reproduce_test SOURCES reproduce_test.cc LIBS nlohmann_json::nlohmann_json
                LABELS "integration" TIMEOUT 600 COST 150)
target_compile_definitions(reproduce_test PRIVATE UAVMEC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           UAVMEC_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
add_dependencies(reproduce_test uavmec_learner uavmec_eval uavmec_compare)

# A wrong or missing network interface in a DDS profile: each process names it and the profile.
uavmec_add_test(dds_profile_test SOURCES dds_profile_test.cc LABELS "integration;dds" TIMEOUT 120)
target_compile_definitions(dds_profile_test PRIVATE UAVMEC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           UAVMEC_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
add_dependencies(dds_profile_test uavmec_learner uavmec_worker uavmec_expert)

# uavmec_checkpoint_hash CKPT...: rl::WeightsHash of each checkpoint, for the shell tests.
add_executable(uavmec_checkpoint_hash checkpoint_hash.cc)
target_link_libraries(uavmec_checkpoint_hash PRIVATE uavmec_rl)

# deploy/run_hosts.sh over three network-namespace hosts (LAN and unicast profiles, link cuts of
# 2 s and 60 s, kill -9 of a host's workers). Needs root, as CI has; fails without it. The 60 s
# cut takes most of its 3-4 minutes.
add_test(NAME multihost_test
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/multihost_test.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(multihost_test PROPERTIES LABELS "integration;netns" TIMEOUT 600 COST 120)

# deploy/slurm/uavmec.sbatch on a Slurm cluster the test makes on this host (munged, slurmctld,
# three slurmd in multiple-slurmd mode) and takes down: a job run to its report and a scancel'ed
# one that leaves a checkpoint. Needs root and slurm-wlm, as CI has; fails without them. Labelled
# netns with the other root-only tests that start system daemons or namespaces (-LE netns leaves
# them out); about half a minute.
add_test(NAME slurm_test
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_test.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(slurm_test PROPERTIES LABELS "integration;netns;slurm" TIMEOUT 300 COST 90)

# deploy/run_local.sh with a worker that fails at start: the launcher stops the run and names it.
add_test(NAME run_local_test
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_local_test.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(run_local_test PROPERTIES LABELS "integration;dds" TIMEOUT 240)

# Faults: kill -9 and resume of the learner in a loop, a second learner, stalls, a frozen learner,
# late peers, a stranger publishing into the run.
uavmec_add_test(fault_test SOURCES fault_test.cc
                LIBS uavmec_learner_lib nlohmann_json::nlohmann_json LABELS "integration;dds"
                TIMEOUT 420 COST 30)
target_compile_definitions(fault_test PRIVATE UAVMEC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           UAVMEC_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
add_dependencies(fault_test uavmec_learner uavmec_worker uavmec_expert)

# A stranger on the run's domain writing where the processes read (transport/contest.h): both
# run.on_contested policies, the stranger speaking first and second, a forged RunInfo.
uavmec_add_test(contest_test SOURCES contest_test.cc
                LIBS uavmec_learner_lib nlohmann_json::nlohmann_json LABELS "integration;dds"
                TIMEOUT 300 COST 30)
target_compile_definitions(contest_test PRIVATE UAVMEC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           UAVMEC_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
add_dependencies(contest_test uavmec_learner uavmec_worker)

# DDS Security (docs/security.md): a PKI per test from deploy/security/make_pki.sh, the processes
# on loopback.xml + secure.xml, outsiders played by uavmec_security_peer. The runs (a secure run
# against a plain one, outsiders, a worker's identity, a tshark capture that needs root) test
# configuration and the PKI, not our code, so the sanitizer pass skips them ("slow"); the
# refusals at start go through our participant error path and run in both passes.
add_executable(uavmec_security_peer security_peer.cc)
target_link_libraries(uavmec_security_peer PRIVATE uavmec_transport)
set(security_tests security_refusal_test)
if(UAVMEC_BUILD_SLOW_TESTS)
  list(APPEND security_tests security_test)
endif()
foreach(t ${security_tests})
  if(t STREQUAL security_test)
    set(labels "integration;dds;security;slow")
  else()
    set(labels "integration;dds;security")
  endif()
  uavmec_add_test(${t} SOURCES ${t}.cc LIBS uavmec_rl nlohmann_json::nlohmann_json
                  LABELS "${labels}" TIMEOUT 150)
  target_compile_definitions(${t} PRIVATE UAVMEC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             UAVMEC_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  add_dependencies(${t} uavmec_learner uavmec_worker uavmec_security_peer)
endforeach()

# uavmec_monitor list / status / echo against a live run, and a killed worker marked LOST.
uavmec_add_test(monitor_it_test SOURCES monitor_it_test.cc
                LIBS uavmec_learner_lib nlohmann_json::nlohmann_json LABELS "integration;dds"
                TIMEOUT 120)
target_compile_definitions(monitor_it_test PRIVATE UAVMEC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           UAVMEC_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
add_dependencies(monitor_it_test uavmec_learner uavmec_worker uavmec_monitor)
