# hil_server: the DDS <-> FC link bridge and its measuring and monitoring
# tools. So far the DDS tools:
#   xvert_listen     subscribe to one topic, print one summary (counts, gaps,
#                    rate, one-way latency); used by integration tests
#   xvert_dds_ping   the publishing half of scripts/dds_hop_bench.sh
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

foreach(app xvert_listen xvert_dds_ping)
  add_executable(${app} apps/${app}.cpp)
  target_link_libraries(${app} PRIVATE xvert_dds CLI11::CLI11 Threads::Threads)
  target_compile_options(${app} PRIVATE ${XVERT_WARNINGS})
endforeach()

# The HIL server proper: the link monitor (pure), the server threads, and the
# xvert_hil_server process. Needs the FC link (drivers/).
if(TARGET xvert_udp AND TARGET xvert_link)
  add_library(xvert_hil STATIC src/link_monitor.cpp src/server.cpp)
  target_include_directories(xvert_hil PUBLIC include)
  target_link_libraries(xvert_hil PUBLIC xvert_dds xvert_rt xvert_udp xvert_link)
  target_compile_options(xvert_hil PRIVATE ${XVERT_WARNINGS})

  add_executable(xvert_hil_server apps/xvert_hil_server.cpp)
  target_link_libraries(xvert_hil_server PRIVATE xvert_hil xvert_sim CLI11::CLI11)
  target_compile_options(xvert_hil_server PRIVATE ${XVERT_WARNINGS})
  target_compile_definitions(xvert_hil_server PRIVATE XVERT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

if(TARGET xvert_hil)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_executable(hil_link_monitor_test ${PROJECT_SOURCE_DIR}/tests/hil/link_monitor_test.cc)
  target_link_libraries(hil_link_monitor_test PRIVATE xvert_hil GTest::gtest_main)
  target_compile_options(hil_link_monitor_test PRIVATE ${XVERT_WARNINGS})
  gtest_discover_tests(hil_link_monitor_test DISCOVERY_TIMEOUT 60)
  add_executable(hil_server_bad_input_test ${PROJECT_SOURCE_DIR}/tests/hil/server_bad_input_test.cc)
  target_link_libraries(hil_server_bad_input_test PRIVATE xvert_hil GTest::gtest_main)
  target_compile_options(hil_server_bad_input_test PRIVATE ${XVERT_WARNINGS})
  gtest_discover_tests(hil_server_bad_input_test DISCOVERY_TIMEOUT 60 PROPERTIES RUN_SERIAL TRUE)
endif()
