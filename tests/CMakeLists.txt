# Every test of the project, one block per part, in the order of the library
# graph (CMakeLists.txt at the top). GoogleTest executables are registered
# with xvert_add_gtest() (top-level CMakeLists.txt) and link exactly the
# libraries they test; test sources are tests/<part>/*_test.cpp.

# Test support, never linked into production code: counting replacements of
# operator new/delete and malloc/free (support/alloc_counter.hpp). An OBJECT
# library so that the replacements are always linked in.
add_library(xvert_alloc_counter OBJECT support/alloc_counter.cpp)
target_include_directories(xvert_alloc_counter PUBLIC support)
target_compile_options(xvert_alloc_counter PRIVATE ${XVERT_WARNINGS})

# ---- rt: xvert_rt.
foreach(name spsc_queue latency_histogram latency_json sequence_tracker clock periodic_timer realtime run_metadata rotating_file)
  xvert_add_gtest(rt_${name}_test SOURCES rt/${name}_test.cpp LIBS xvert_rt)
endforeach()
xvert_add_gtest(rt_alloc_counter_test SOURCES rt/alloc_counter_test.cpp LIBS xvert_rt xvert_alloc_counter)
xvert_add_gtest(rt_soak_lines_test SOURCES rt/soak_lines_test.cpp LIBS xvert_rt xvert_alloc_counter)
xvert_add_gtest(rt_hand_off_test SOURCES rt/hand_off_test.cpp LIBS xvert_rt xvert_alloc_counter)

# ---- controllers: xvert_ctrl, xvert_ctrl_config.
xvert_add_gtest(controllers_filters_test SOURCES controllers/filters_test.cpp LIBS xvert_ctrl)
xvert_add_gtest(controllers_madgwick_test SOURCES controllers/madgwick_test.cpp LIBS xvert_ctrl)
xvert_add_gtest(controllers_gains_config_test SOURCES controllers/gains_config_test.cpp LIBS xvert_ctrl_config)
# The controllers against the plant's hover trim (config/xvert.yaml).
xvert_add_gtest(controllers_controllers_test SOURCES controllers/controllers_test.cpp LIBS xvert_sim_config)

# ---- link: xvert_link, xvert_udp, xvert_can (drivers/). The protocol test
# reads drivers/PROTOCOL.md (worked examples) and the seed corpus; the CAN
# link test tests/link/data/replay_handwritten.log; the candump log test runs
# can-utils' log2asc and log2long when they are installed (skips if not).
xvert_add_gtest(link_protocol_test SOURCES link/protocol_test.cpp LIBS xvert_link)
xvert_add_gtest(link_cobs_test SOURCES link/cobs_test.cpp LIBS xvert_link)
foreach(name udp_transport impairment)
  xvert_add_gtest(link_${name}_test SOURCES link/${name}_test.cpp LIBS xvert_udp xvert_alloc_counter)
endforeach()
foreach(name can_mapping candump_log can_transport can_link)
  xvert_add_gtest(link_${name}_test SOURCES link/${name}_test.cpp LIBS xvert_can)
endforeach()
xvert_add_gtest(link_message_link_test SOURCES link/message_link_test.cpp LIBS xvert_fc_link)

set(XVERT_FUZZ_BIN ${CMAKE_CURRENT_BINARY_DIR})
# The codec under libFuzzer (tests/link/protocol_fuzz.cpp, ctest
# link.protocol_fuzz, label fuzz), built with clang++ by a custom command
# (the project's compiler is g++, which has no libFuzzer). Needs clang's libFuzzer runtime
# (Debian: libclang-rt-14-dev); checked once at configure time so that a
# missing runtime skips the fuzzer with a warning instead of breaking the
# build. ctest runs it for a bounded 20 s on a build-dir copy of the seed
# corpus (libFuzzer adds what it finds to that copy, never to the sources).
find_program(XVERT_CLANGXX NAMES clang++ clang++-14)
if(XVERT_CLANGXX AND NOT DEFINED CACHE{XVERT_CLANG_HAS_LIBFUZZER})
  set(_probe_dir ${XVERT_FUZZ_BIN}/libfuzzer_probe)
  file(WRITE ${_probe_dir}/probe.cc
       "#include <cstddef>\n#include <cstdint>\n"
       "extern \"C\" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }\n")
  execute_process(
    COMMAND ${XVERT_CLANGXX} -std=c++20 -fsanitize=fuzzer,address,undefined ${_probe_dir}/probe.cc -o ${_probe_dir}/probe
    RESULT_VARIABLE _probe_rc OUTPUT_QUIET ERROR_QUIET)
  if(_probe_rc EQUAL 0)
    set(XVERT_CLANG_HAS_LIBFUZZER ON CACHE BOOL "clang++ links -fsanitize=fuzzer,address,undefined")
  else()
    set(XVERT_CLANG_HAS_LIBFUZZER OFF CACHE BOOL "clang++ links -fsanitize=fuzzer,address,undefined")
  endif()
endif()

if(XVERT_CLANGXX AND XVERT_CLANG_HAS_LIBFUZZER)
  # Not named after the target: Ninja would see the file and the phony
  # target as one node.
  set(XVERT_LINK_FUZZER ${XVERT_FUZZ_BIN}/link_protocol_fuzzer)
  set(XVERT_LINK_FUZZ_SRC ${PROJECT_SOURCE_DIR}/tests/link/protocol_fuzz.cpp)
  set(XVERT_LINK_SEED_DIR ${PROJECT_SOURCE_DIR}/tests/link/fuzz_corpus)
  set(XVERT_LINK_FUZZ_CORPUS ${XVERT_FUZZ_BIN}/link_protocol_fuzz_corpus)
  set(XVERT_LINK_FUZZ_ARTIFACTS ${XVERT_FUZZ_BIN}/link_protocol_fuzz_artifacts)
  file(GLOB XVERT_LINK_SEEDS CONFIGURE_DEPENDS ${XVERT_LINK_SEED_DIR}/*)

  add_custom_command(
    OUTPUT ${XVERT_LINK_FUZZER}
    COMMAND ${XVERT_CLANGXX} -std=c++20 -g -O1 -fsanitize=fuzzer,address,undefined
            -fno-sanitize-recover=all -Wall -Wextra -Wconversion -Wno-sign-conversion -Werror
            -I${PROJECT_SOURCE_DIR}/drivers/include ${XVERT_LINK_FUZZ_SRC} -o ${XVERT_LINK_FUZZER}
    DEPENDS ${XVERT_LINK_FUZZ_SRC} ${PROJECT_SOURCE_DIR}/drivers/include/xvert/link/protocol.hpp
    COMMENT "Building libFuzzer target link_protocol_fuzz with ${XVERT_CLANGXX}"
    VERBATIM)
  add_custom_command(
    OUTPUT ${XVERT_FUZZ_BIN}/link_protocol_fuzz_corpus.stamp
    COMMAND ${CMAKE_COMMAND} -E make_directory ${XVERT_LINK_FUZZ_CORPUS} ${XVERT_LINK_FUZZ_ARTIFACTS}
    COMMAND ${CMAKE_COMMAND} -E copy_directory ${XVERT_LINK_SEED_DIR} ${XVERT_LINK_FUZZ_CORPUS}
    COMMAND ${CMAKE_COMMAND} -E touch ${XVERT_FUZZ_BIN}/link_protocol_fuzz_corpus.stamp
    DEPENDS ${XVERT_LINK_SEEDS}
    COMMENT "Copying the link protocol seed corpus"
    VERBATIM)
  add_custom_target(link_protocol_fuzz ALL
    DEPENDS ${XVERT_LINK_FUZZER} ${XVERT_FUZZ_BIN}/link_protocol_fuzz_corpus.stamp)

  add_test(NAME link.protocol_fuzz
           COMMAND ${XVERT_LINK_FUZZER} -max_total_time=20 -rss_limit_mb=1024 -print_final_stats=1
                   -artifact_prefix=${XVERT_LINK_FUZZ_ARTIFACTS}/ ${XVERT_LINK_FUZZ_CORPUS})
  # CPU-bound for 20 s on a 2-core machine: keep it away from timing tests.
  set_tests_properties(link.protocol_fuzz PROPERTIES TIMEOUT 120 RUN_SERIAL TRUE LABELS fuzz)
elseif(XVERT_CLANGXX)
  message(WARNING "xvert_link: ${XVERT_CLANGXX} cannot link -fsanitize=fuzzer,address,undefined (install "
                  "libclang-rt-14-dev, then remove XVERT_CLANG_HAS_LIBFUZZER from the cache): "
                  "link_protocol_fuzz and the test link.protocol_fuzz are skipped")
else()
  message(STATUS "xvert_link: no clang++: link_protocol_fuzz and the test link.protocol_fuzz are skipped")
endif()

# ---- dds: xvert_dds; rig: xvert_rig_config (idl/).
xvert_add_gtest(dds_participant_test SOURCES dds/participant_test.cpp LIBS xvert_dds
                PREFIX "dds." PROPERTIES TIMEOUT 60)
xvert_add_gtest(rig_config_test SOURCES rig/rig_config_test.cpp LIBS xvert_rig_config)

# ---- rt_sim: xvert_sim, xvert_sim_config.
xvert_add_gtest(rt_sim_metrics_test SOURCES rt_sim/metrics_test.cpp LIBS xvert_sim)
foreach(name closed_loop command_timeline config_io delay_replay dispersion fc_model model sensors sonar_fault wind)
  xvert_add_gtest(rt_sim_${name}_test SOURCES rt_sim/${name}_test.cpp LIBS xvert_sim_config)
endforeach()

# ---- mcap: xvert_mcap, xvert_mcap_rec, xvert_foxglove_ws (hil_server/mcap.cmake).
xvert_add_gtest(hil_mcap_writer_test SOURCES hil/mcap_writer_test.cpp LIBS xvert_mcap_rec PREFIX "mcap.")
target_include_directories(hil_mcap_writer_test PRIVATE ${CMAKE_BINARY_DIR}/hil_server/gen)
# Foxglove's readers against a real recording (tests/interop/mcap): npm
# packages installed into the build tree at test time; 77 (skip) without
# node or the registry. Real processes in real time: one at a time.
add_test(NAME interop.mcap_foxglove
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/interop/mcap/mcap_foxglove.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(interop.mcap_foxglove PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 240 RUN_SERIAL TRUE)
if(TARGET xvert_foxglove_bridge)
  find_package(nlohmann_json 3 CONFIG REQUIRED)  # imported targets are per directory
  xvert_add_gtest(hil_foxglove_ws_test SOURCES hil/foxglove_ws_test.cpp
                  LIBS xvert_foxglove_ws nlohmann_json::nlohmann_json PREFIX "foxglove." PROPERTIES TIMEOUT 60)
  # Two WebSocket clients (Node, npm packages as above) during a 10 s HITL run.
  add_test(NAME interop.foxglove_bridge
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/interop/mcap/foxglove_bridge.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(interop.foxglove_bridge PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 180 RUN_SERIAL TRUE)
  # The bridge of a lab (--all): two lockstep rigs under /<rig>/..., one client.
  add_test(NAME interop.foxglove_bridge_lab
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/interop/mcap/foxglove_bridge_lab.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(interop.foxglove_bridge_lab PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 240 RUN_SERIAL TRUE)
else()
  add_test(NAME interop.foxglove_bridge
           COMMAND sh -c "echo 'SKIP: xvert_foxglove_bridge not built: needs libwebsocketpp-dev, libasio-dev, nlohmann-json3-dev'; exit 77")
  set_tests_properties(interop.foxglove_bridge PROPERTIES SKIP_RETURN_CODE 77)
  add_test(NAME interop.foxglove_bridge_lab
           COMMAND sh -c "echo 'SKIP: xvert_foxglove_bridge not built: needs libwebsocketpp-dev, libasio-dev, nlohmann-json3-dev'; exit 77")
  set_tests_properties(interop.foxglove_bridge_lab PROPERTIES SKIP_RETURN_CODE 77)
endif()

# ---- node: xvert_rt_node (its real-time step allocates nothing: the
# allocation counter replaces operator new and malloc).
xvert_add_gtest(node_rt_loop_test SOURCES node/rt_loop_test.cpp LIBS xvert_rt_node xvert_alloc_counter)
xvert_add_gtest(node_command_check_test SOURCES node/command_check_test.cpp LIBS xvert_rt_node)

# ---- hil: xvert_hil, xvert_tune, xvert_monitor (hil_server/).
xvert_add_gtest(hil_link_monitor_test SOURCES hil/link_monitor_test.cpp LIBS xvert_hil)
xvert_add_gtest(hil_server_bad_input_test SOURCES hil/server_bad_input_test.cpp LIBS xvert_hil
                PROPERTIES RUN_SERIAL TRUE)
xvert_add_gtest(hil_can_replay_test SOURCES hil/can_replay_test.cpp LIBS xvert_hil
                DEFINITIONS XVERT_CAN_REPLAY="$<TARGET_FILE:xvert_can_replay>")
xvert_add_gtest(hil_tune_test SOURCES hil/tune_test.cpp LIBS xvert_tune
                DEFINITIONS XVERT_HIL_TUNE="$<TARGET_FILE:xvert_hil_tune>")
xvert_add_gtest(hil_monitor_test SOURCES hil/monitor_test.cpp LIBS xvert_monitor PREFIX "monitor.")

# ---- The library graph against its documented order (scripts/check_graph.sh).
add_test(NAME graph.library_order COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check_graph.sh ${CMAKE_BINARY_DIR})
set_tests_properties(graph.library_order PROPERTIES TIMEOUT 300)
# ---- No process function over 120 lines (scripts/function_lengths.py).
add_test(NAME graph.function_lengths COMMAND python3 ${PROJECT_SOURCE_DIR}/scripts/function_lengths.py ${PROJECT_SOURCE_DIR})

# Benchmarks (Google Benchmark): built with the tests, run by
# scripts/bench.sh, never timed inside ctest.
find_package(benchmark REQUIRED)
add_executable(sim_bench bench/sim_bench.cpp)
target_link_libraries(sim_bench PRIVATE xvert_sim_config benchmark::benchmark)
target_compile_options(sim_bench PRIVATE ${XVERT_WARNINGS})
target_compile_definitions(sim_bench PRIVATE XVERT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# A stranger on the rig's domain (tools/command_intruder.cpp): the
# integration test stranger_commands runs it beside real rigs.
add_executable(xvert_test_intruder tools/command_intruder.cpp)
target_link_libraries(xvert_test_intruder PRIVATE xvert_dds)
target_compile_options(xvert_test_intruder PRIVATE ${XVERT_WARNINGS})

# Integration tests with real processes (tests/integration/*.sh); exit code
# 77 reports a skip (with its reason on stdout). Run one at a time: they
# pace real-time loops on a 2-core machine.
foreach(t frames_reach_reader lockstep_deterministic lockstep_virtual_delay dds_across_netns signal_and_refusal
          stranger_commands failsafe_stale_path full_disk server_policy_late command_pairing hitl_loop_controllers hitl_loop_netns hitl_loop_impairment hitl_loop_reboot hitl_loop_can)
  add_test(NAME integration.${t}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/${t}.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(integration.${t} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 180 RUN_SERIAL TRUE)
endforeach()
# Three whole lockstep flights: about 30 s on an idle machine, but each took
# 90 s at a load of 10 to 11 (every step waits for six wake-ups); each flight
# has 300 s (hitl_loop_controllers.sh).
set_tests_properties(integration.hitl_loop_controllers PROPERTIES TIMEOUT 960)

# DDS Security (hil_server/README.md, "DDS Security"): the strangers'
# commands with the rig's security on and, for the command gate alone, off;
# a stranger's frames against a server with and without security.
add_test(NAME integration.stranger_commands_no_security
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/stranger_commands.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR} open)
add_test(NAME integration.stranger_frames
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/stranger_frames.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(integration.stranger_commands_no_security integration.stranger_frames PROPERTIES
                     SKIP_RETURN_CODE 77 TIMEOUT 180 RUN_SERIAL TRUE LABELS integration)

# Processor in the loop: BNC, NDI and INDI fly the whole benchmark maneuver
# in lockstep through xvert_hil_server with the firmware image in QEMU's
# microbit machine and with the x86 emulator; the commands agree bit for
# bit, open loop (the image's frames replayed) and closed loop (the same
# ground truth, RMS_q and mu). Skips (77) without qemu-system-arm or the ARM
# toolchain.
add_test(NAME integration.pil_lockstep
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/pil_lockstep.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(integration.pil_lockstep PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 1200 RUN_SERIAL TRUE LABELS integration)

# xvert_batch's FC vehicle, Monte Carlo and mismatch sweep as a user runs
# them: no real time, about 40 flights of the benchmark maneuver.
add_test(NAME integration.batch_monte_carlo
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/batch_monte_carlo.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(integration.batch_monte_carlo PROPERTIES TIMEOUT 300)
add_test(NAME integration.trim_dispersions
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/trim_dispersions.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(integration.trim_dispersions PROPERTIES TIMEOUT 120)

# A Monte Carlo campaign and a tuning under `mpirun -np 2`, bit for bit the
# single process's (skipped without Open MPI).
add_test(NAME integration.batch_mpi
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/batch_mpi.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(integration.batch_mpi PROPERTIES TIMEOUT 400 SKIP_RETURN_CODE 77)

# Measure, re-tune, verify (scripts/retune.sh with BNC): about 3.5 minutes
# of real-time loops and one tuning run.
add_test(NAME integration.retune_verify
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/retune_verify.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(integration.retune_verify PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 480 RUN_SERIAL TRUE)

# The 5-minute soak of the whole loop at 200 Hz (scripts/soak.sh): 60,000
# frames each accounted for, RSS flat after the first minute, summaries
# every minute, the report's PNGs written.
add_test(NAME integration.soak_5min
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/soak_5min.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(integration.soak_5min PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 RUN_SERIAL TRUE)

# hil_monitor against a running loop: rates, counts against the processes'
# reports, an FC frozen with SIGSTOP shown within 2 s.
add_test(NAME integration.monitor_live
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/monitor_live.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(integration.monitor_live PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 RUN_SERIAL TRUE)

# A lab of rigs (hil_server/README.md, "A lab of rigs"): three lockstep HITL
# loops on one domain, each in its own partition, seen by one
# `xvert_hil_monitor --all`; then the same with discovery through a Fast DDS
# Discovery Server, in a network namespace without multicast (skips without
# fastdds-tools or network namespaces). Lockstep on a loaded 2-vCPU host is
# slow: about 40 s each here.
foreach(mode multicast discovery_server)
  add_test(NAME integration.lab_three_rigs_${mode}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/lab_three_rigs.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${mode})
  set_tests_properties(integration.lab_three_rigs_${mode} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE
                       LABELS integration)
endforeach()

# A second DDS implementation reads the rig's topics (tests/interop): Cyclone
# DDS from Debian, cyclonedds-dev (library, CMake package) and
# cyclonedds-tools (idlc). Without them the test is registered as a skip
# that says what is missing.
find_package(CycloneDDS QUIET)
find_program(XVERT_CYCLONE_IDLC idlc)
if(CycloneDDS_FOUND AND XVERT_CYCLONE_IDLC)
  add_subdirectory(interop)
else()
  set(XVERT_CYCLONE_MISSING "")
  if(NOT CycloneDDS_FOUND)
    string(APPEND XVERT_CYCLONE_MISSING " the CycloneDDS CMake package (Debian cyclonedds-dev)")
  endif()
  if(NOT XVERT_CYCLONE_IDLC)
    string(APPEND XVERT_CYCLONE_MISSING " idlc (Debian cyclonedds-tools)")
  endif()
  add_test(NAME interop.cyclone_reads_fast_dds
           COMMAND sh -c "echo 'SKIP: Cyclone DDS interoperability test not built: missing${XVERT_CYCLONE_MISSING}'; exit 77")
  set_tests_properties(interop.cyclone_reads_fast_dds PROPERTIES SKIP_RETURN_CODE 77)
endif()

# The emulated flight controller against its protocol (a shell test; exit
# 77 when the binaries are not built).
add_test(NAME emulator.fc_emulator
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/emulator/fc_emulator_test.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(emulator.fc_emulator PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 RUN_SERIAL TRUE)

# --m0-time: the emulator's replies wait for the modelled Cortex-M0+ time of
# their step (a table like scripts/firmware_cycles.sh's; exit 77 when the
# binaries are not built).
add_test(NAME emulator.fc_emulator_m0_time
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/emulator/fc_emulator_m0_time_test.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(emulator.fc_emulator_m0_time PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 RUN_SERIAL TRUE)

# The Arduino sketch's portable sources, as prepare_sketch.sh lays them out,
# compile for the Cortex-M0+ (the .ino itself needs the Arduino core and
# arduino-cli, which this machine does not have).
add_test(NAME firmware.sketch_sources_compile
         COMMAND bash ${PROJECT_SOURCE_DIR}/controllers/arduino/prepare_sketch.sh --controller INDI
                 --gains ${PROJECT_SOURCE_DIR}/config/gains/hitl.yaml --check)
set_tests_properties(firmware.sketch_sources_compile PROPERTIES TIMEOUT 300)

# The compute time of one control step on the modelled Cortex-M0+
# (scripts/firmware_cycles.sh, controllers/firmware/m0_cycles.py) over the
# first 22 s of the benchmark flight: the model reproduces calib.S's hand
# count exactly, BNC, NDI and INDI stay under the 5 ms period, the counts are
# deterministic. Skips (77) without python3-unicorn, python3-pyelftools,
# python3-capstone or the cross compiler; builds xvert_batch and
# xvert_gen_fc_params if they are missing.
add_test(NAME firmware.m0_cycles
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/firmware/m0_cycles_test.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(firmware.m0_cycles PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)
