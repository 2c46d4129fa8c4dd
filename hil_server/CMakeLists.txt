# hil_server: the DDS <-> FC-link bridge and its measuring, monitoring and
# re-tuning tools. Their tests are registered by tests/CMakeLists.txt
# ("hil" and "monitor" blocks).
#   xvert_hil      the link monitor (pure), the server threads, the FC link
#                  over UDP or SocketCAN, the candump recorder and the offline
#                  replay of a candump log
#   xvert_tune     the latency log / report -> a DelayModel; the objective,
#                  NLopt's search, the delay margin (re-tuning for the
#                  measured delay)
#   xvert_monitor  hil_monitor's aggregation and CSV rows (pure); the app
#                  adds DDS and files
# Apps:
#   xvert_listen       subscribe to one topic, print one summary (counts,
#                      gaps, rate, one-way latency); used by integration tests
#   xvert_dds_ping     the publishing half of scripts/dds_hop_bench.sh
#   xvert_hil_server   the HIL server process
#   xvert_hil_tune     delay | tune | margin
#   xvert_can_replay   a candump log -> the server's latency report
#   xvert_hil_monitor  watches a rig from its DDS topics
find_package(NLopt REQUIRED)

add_library(xvert_hil STATIC
  src/link_monitor.cpp src/report_text.cpp
  src/can_replay.cpp
  # The server: RunServer (server.cpp) composes these, one part a file.
  src/server.cpp src/server_report.cpp src/server_endpoints.cpp src/link_scheduling.cpp
  src/downlink_path.cpp src/taken_frames.cpp
  src/uplink_thread.cpp src/uplink_path.cpp src/link_session.cpp src/command_publisher.cpp
  src/missing_reply_policy.cpp src/rejection_log.cpp src/server_time.cpp
  src/link_stats_publisher.cpp src/telemetry_publisher.cpp src/soak_summary.cpp
  src/log_thread.cpp src/log_lines.cpp src/latency_log_writer.cpp
)
target_include_directories(xvert_hil PUBLIC include)
target_link_libraries(xvert_hil PUBLIC xvert_dds xvert_rt xvert_fc_link)
target_compile_options(xvert_hil PRIVATE ${XVERT_WARNINGS})

add_library(xvert_tune STATIC src/latency_log.cpp src/tuner.cpp)
target_include_directories(xvert_tune PUBLIC include)
target_link_libraries(xvert_tune PUBLIC xvert_sim_config xvert_ranks NLopt::nlopt Threads::Threads)
target_compile_options(xvert_tune PRIVATE ${XVERT_WARNINGS})

add_library(xvert_monitor STATIC src/monitor.cpp src/monitor_csv.cpp)
target_include_directories(xvert_monitor PUBLIC include)
target_link_libraries(xvert_monitor PUBLIC xvert_msgs xvert_rt)
target_compile_options(xvert_monitor PRIVATE ${XVERT_WARNINGS})

add_executable(xvert_listen apps/xvert_listen.cpp apps/fastdds_log.cpp)
target_link_libraries(xvert_listen PRIVATE xvert_dds xvert_rt xvert_rig_config CLI11::CLI11)
target_compile_definitions(xvert_listen PRIVATE XVERT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_executable(xvert_dds_ping apps/xvert_dds_ping.cpp)
target_link_libraries(xvert_dds_ping PRIVATE xvert_dds xvert_rig_config CLI11::CLI11 Threads::Threads)
target_compile_definitions(xvert_dds_ping PRIVATE XVERT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(xvert_hil_server apps/xvert_hil_server.cpp)
target_link_libraries(xvert_hil_server PRIVATE xvert_hil xvert_rig_config xvert_sim_config CLI11::CLI11)
target_compile_definitions(xvert_hil_server PRIVATE XVERT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The firmware header is written by xvert_gen_fc_params (controllers/emulator).
add_executable(xvert_hil_tune apps/xvert_hil_tune.cpp)
target_link_libraries(xvert_hil_tune PRIVATE xvert_tune xvert_rig_config CLI11::CLI11)
target_compile_definitions(xvert_hil_tune PRIVATE XVERT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           XVERT_GEN_FC_PARAMS="$<TARGET_FILE:xvert_gen_fc_params>")
add_dependencies(xvert_hil_tune xvert_gen_fc_params)

add_executable(xvert_can_replay apps/xvert_can_replay.cpp)
target_link_libraries(xvert_can_replay PRIVATE xvert_hil CLI11::CLI11)

add_executable(xvert_hil_monitor apps/xvert_hil_monitor.cpp apps/observer_dds.cpp apps/fastdds_log.cpp)
target_link_libraries(xvert_hil_monitor PRIVATE xvert_monitor xvert_rig_config xvert_rt CLI11::CLI11 Threads::Threads)
target_compile_definitions(xvert_hil_monitor PRIVATE XVERT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

foreach(app xvert_listen xvert_dds_ping xvert_hil_server xvert_hil_tune xvert_can_replay xvert_hil_monitor)
  target_compile_options(${app} PRIVATE ${XVERT_WARNINGS})
endforeach()

# MCAP recording and the Foxglove bridge (their own file: mcap.cmake).
include(${CMAKE_CURRENT_SOURCE_DIR}/mcap.cmake)
