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
