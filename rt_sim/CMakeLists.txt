# rt_sim: the X-Vert plant and the simulators around it.
#   xvert_sim         the plant, sensors, references, metrics, the batch
#                     closed loop, the delay model. Pure model code: no
#                     clocks, threads, YAML or DDS here.
#   xvert_sim_config  the vehicle and maneuver files (config/xvert.yaml,
#                     config/maneuver_*.yaml) and the experiments assembled
#                     from them with a gain preset (config/, include/).
#   xvert_rt_node     the real-time simulator node: the SCHED_FIFO loop and
#                     its DDS threads (node/).
# (The real-time library xvert_rt and the YAML engine xvert_yaml live in
# rt/ and yaml/, added from the top level before every other part.)
add_library(xvert_sim STATIC
  src/model.cpp
  src/sensors.cpp
  src/maneuver.cpp
  src/trim.cpp
  src/metrics.cpp
  src/closed_loop.cpp
  src/simulator.cpp
  src/delay_model.cpp
  src/dispersion.cpp
  src/statistics.cpp
  src/wind.cpp
)
target_include_directories(xvert_sim PUBLIC include)
target_link_libraries(xvert_sim PUBLIC xvert_ctrl Eigen3::Eigen)
target_compile_options(xvert_sim PRIVATE ${XVERT_WARNINGS})

add_library(xvert_sim_config STATIC config/src/config_io.cpp config/src/experiment.cpp config/src/dispersion_io.cpp
  config/src/campaign.cpp config/src/wind_io.cpp)
target_include_directories(xvert_sim_config PUBLIC config/include)
target_link_libraries(xvert_sim_config PUBLIC xvert_sim xvert_ctrl_config xvert_yaml)
target_compile_options(xvert_sim_config PRIVATE ${XVERT_WARNINGS})

foreach(app xvert_batch xvert_trim)
  add_executable(${app} apps/${app}.cpp)
  target_link_libraries(${app} PRIVATE xvert_sim_config CLI11::CLI11)
  target_compile_definitions(${app} PRIVATE XVERT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_compile_options(${app} PRIVATE ${XVERT_WARNINGS})
endforeach()
target_sources(xvert_batch PRIVATE apps/batch_campaign.cpp apps/plot_script.cpp)
target_link_libraries(xvert_batch PRIVATE xvert_ranks)

add_library(xvert_rt_node STATIC node/command_check.cpp node/command_path_watch.cpp node/command_writer_gate.cpp node/rt_loop.cpp
  node/dds_bridge.cpp node/thread_placement.cpp node/node_dds.cpp node/responder.cpp node/command_intake.cpp
  node/truth_recorder.cpp node/tracking_recorder.cpp node/soak_summary.cpp node/live_lines.cpp
  node/publisher.cpp node/loop_thread.cpp node/report.cpp node/node.cpp)
target_include_directories(xvert_rt_node PUBLIC node)
target_link_libraries(xvert_rt_node PUBLIC xvert_sim_config xvert_rt xvert_dds xvert_fc_exchange)
target_compile_options(xvert_rt_node PRIVATE ${XVERT_WARNINGS})

add_executable(xvert_rt_sim apps/xvert_rt_sim.cpp)
target_link_libraries(xvert_rt_sim PRIVATE xvert_rt_node xvert_rig_config CLI11::CLI11)
target_compile_options(xvert_rt_sim PRIVATE ${XVERT_WARNINGS})
target_compile_definitions(xvert_rt_sim PRIVATE XVERT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
