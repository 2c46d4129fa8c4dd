find_package(GTest REQUIRED)
include(GoogleTest)

# xvert_add_test(name source...): one GoogleTest executable, registered with
# ctest test by test.
function(xvert_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE xvert_sim GTest::gtest_main)
  target_compile_options(${name} PRIVATE ${XVERT_WARNINGS})
  target_compile_definitions(${name} PRIVATE XVERT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

file(GLOB XVERT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*_test.cpp)
foreach(src ${XVERT_TEST_SOURCES})
  get_filename_component(stem ${src} NAME_WE)
  get_filename_component(dir ${src} DIRECTORY)
  get_filename_component(part ${dir} NAME)
  xvert_add_test(${part}_${stem} ${src})
endforeach()

# Benchmarks (Google Benchmark): built with the tests, run by
# scripts/bench.sh, never timed inside ctest.
find_package(benchmark REQUIRED)
add_executable(sim_bench bench/sim_bench.cpp)
target_link_libraries(sim_bench PRIVATE xvert_sim benchmark::benchmark)
target_compile_options(sim_bench PRIVATE ${XVERT_WARNINGS})
target_compile_definitions(sim_bench PRIVATE XVERT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Integration tests with real processes (tests/integration/*.sh); exit code
# 77 reports a skip (with its reason on stdout). Run one at a time: they
# pace real-time loops on a 2-core machine.
if(TARGET xvert_rt_sim AND TARGET xvert_listen)
  foreach(t frames_reach_reader lockstep_deterministic dds_across_netns signal_and_refusal
            hitl_loop_controllers hitl_loop_netns hitl_loop_impairment hitl_loop_reboot)
    add_test(NAME integration.${t}
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/${t}.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
    set_tests_properties(integration.${t} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 180 RUN_SERIAL TRUE)
  endforeach()
endif()

# The emulated flight controller against its protocol (a shell test; exit
# 77 when the binaries are not built).
add_test(NAME emulator.fc_emulator
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/emulator/fc_emulator_test.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(emulator.fc_emulator PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 RUN_SERIAL TRUE)

# The Arduino sketch's portable sources, as prepare_sketch.sh lays them out,
# compile for the Cortex-M0+ (the .ino itself needs the Arduino core and
# arduino-cli, which this machine does not have).
add_test(NAME firmware.sketch_sources_compile
         COMMAND bash ${PROJECT_SOURCE_DIR}/controllers/arduino/prepare_sketch.sh --controller INDI
                 --gains ${PROJECT_SOURCE_DIR}/config/gains/hitl.yaml --check)
set_tests_properties(firmware.sketch_sources_compile PROPERTIES TIMEOUT 300)
