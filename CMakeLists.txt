# xvert-hitl: the X-Vert tail-sitter's hardware-in-the-loop rig.
#
# The library graph is a DAG, written as target_link_libraries; the parts are
# added below in dependency order, leaves first. A library may link only the
# libraries above it in this list (scripts/check_graph.sh, ctest
# graph.library_order, fails otherwise):
#
#   xvert_rt            rt_sim/rt           libc, pthread (zlib optional)
#   xvert_yaml          rt_sim/yaml         yaml-cpp
#   xvert_ranks         rt_sim/ranks        MPI, when installed (campaigns over mpirun's ranks)
#   xvert_ctrl          controllers         -  (portable, cross-compiled)
#   xvert_ctrl_config   controllers/config  xvert_ctrl xvert_yaml Eigen
#   xvert_link          drivers             -  (header-only, portable)
#   xvert_udp           drivers             -
#   xvert_can           drivers             xvert_link
#   xvert_fc_link       drivers             xvert_udp xvert_can xvert_rt  (the two-sided server <-> FC link)
#   xvert_fc_exchange   controllers/exchange xvert_ctrl xvert_link  (header-only, portable)
#   xvert_msgs          idl                 Fast DDS (generated types)
#   xvert_dds           idl                 xvert_msgs xvert_rt
#   xvert_rig_config    idl/rig             xvert_dds xvert_yaml
#   xvert_sim           rt_sim              xvert_ctrl Eigen  (pure: no YAML, DDS, rt)
#   xvert_sim_config    rt_sim/config       xvert_sim xvert_ctrl_config xvert_yaml
#   xvert_rt_node       rt_sim/node         xvert_sim_config xvert_rt xvert_dds xvert_fc_exchange
#   xvert_hil           hil_server          xvert_dds xvert_rt xvert_fc_link
#   xvert_tune          hil_server          xvert_sim_config xvert_ranks NLopt
#   xvert_monitor       hil_server          xvert_msgs xvert_rt
#   xvert_mcap          hil_server          -  (the MCAP writer)
#   xvert_mcap_rec      hil_server          xvert_mcap xvert_dds xvert_monitor
#   xvert_foxglove_ws   hil_server          WebSocket++, nlohmann JSON (C++17)
#   xvert_alloc_counter tests/support       -  (tests only)
#   xvert_cyclone_msgs  tests/interop       Cyclone DDS (tests only)
#
# Executables come with their part; the host tools around the portable
# controllers (controllers/emulator) need the simulator and the transports,
# so they are added after rt_sim/. Tests are registered by tests/, last, each
# with xvert_add_gtest() and exactly the libraries it needs.
cmake_minimum_required(VERSION 3.20)
project(xvert_hitl VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

option(XVERT_WERROR "Treat warnings as errors in project code" ON)
set(XVERT_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
if(XVERT_WERROR)
  list(APPEND XVERT_WARNINGS -Werror)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(Threads REQUIRED)
find_package(CLI11 REQUIRED)

enable_testing()

# xvert_add_gtest(<name> SOURCES <file>... LIBS <target>...
#                 [PREFIX <ctest prefix>] [DEFINITIONS <def>...] [PROPERTIES <prop> <value>...])
# One GoogleTest executable linking exactly LIBS (and gtest_main), built with
# the project's warnings and XVERT_SOURCE_DIR, registered with ctest test by
# test (names Suite.Test, after PREFIX when given).
find_package(GTest REQUIRED)
include(GoogleTest)
function(xvert_add_gtest name)
  cmake_parse_arguments(PARSE_ARGV 1 T "" "PREFIX" "SOURCES;LIBS;DEFINITIONS;PROPERTIES")
  if(T_UNPARSED_ARGUMENTS OR NOT T_SOURCES)
    message(FATAL_ERROR "xvert_add_gtest(${name}): SOURCES required; unexpected: ${T_UNPARSED_ARGUMENTS}")
  endif()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main)
  target_compile_options(${name} PRIVATE ${XVERT_WARNINGS})
  target_compile_definitions(${name} PRIVATE XVERT_SOURCE_DIR="${PROJECT_SOURCE_DIR}" ${T_DEFINITIONS})
  set(discover DISCOVERY_TIMEOUT 60)
  if(T_PREFIX)
    list(APPEND discover TEST_PREFIX ${T_PREFIX})
  endif()
  if(T_PROPERTIES)
    list(APPEND discover PROPERTIES ${T_PROPERTIES})
  endif()
  gtest_discover_tests(${name} ${discover})
endfunction()

add_subdirectory(rt_sim/rt)              # xvert_rt
add_subdirectory(rt_sim/yaml)            # xvert_yaml
add_subdirectory(rt_sim/ranks)           # xvert_ranks
add_subdirectory(controllers)            # xvert_ctrl, xvert_ctrl_config
add_subdirectory(drivers)                # xvert_link, xvert_udp, xvert_can, xvert_fc_link; UDP tools
add_subdirectory(controllers/exchange)   # xvert_fc_exchange
add_subdirectory(idl)                    # xvert_msgs, xvert_dds, xvert_rig_config
add_subdirectory(rt_sim)                 # xvert_sim, xvert_sim_config, xvert_rt_node; simulator apps
add_subdirectory(controllers/emulator)   # FC emulator, probe, firmware header generator
add_subdirectory(controllers/pil)        # processor-in-the-loop bridge and replay (with the ARM toolchain)
add_subdirectory(hil_server)             # xvert_hil, xvert_tune, xvert_monitor; server, tools
add_subdirectory(tests)                  # every test
