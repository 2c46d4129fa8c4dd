# Host tools around the portable flight code: the FC emulator (the same
# FlightController behind the FC-link protocol, over UDP or CAN), its test
# client, and the generator of the firmware's parameter header. Added by the
# top level after rt_sim/ (they link the simulator's configuration and the
# transports); the binaries go to ${CMAKE_BINARY_DIR}/controllers/.
set(XVERT_CONTROLLERS_BIN ${CMAKE_BINARY_DIR}/controllers)

add_executable(xvert_gen_fc_params gen_fc_params.cpp)
target_link_libraries(xvert_gen_fc_params PRIVATE xvert_sim_config CLI11::CLI11)
target_compile_definitions(xvert_gen_fc_params PRIVATE XVERT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The emulator: main (fc_emulator.cpp) composes the classes beside it, one a file.
add_executable(xvert_fc_emulator fc_emulator.cpp emulator_options.cpp emulator_setup.cpp m0_time.cpp
               processing_delay.cpp emulated_fc.cpp soak_summary.cpp emulator_report.cpp loop_thread.cpp
               exchange_loop.cpp)
target_link_libraries(xvert_fc_emulator PRIVATE xvert_sim_config xvert_rig_config xvert_rt xvert_fc_link xvert_link
                      xvert_fc_exchange CLI11::CLI11)
target_compile_definitions(xvert_fc_emulator PRIVATE XVERT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(xvert_fc_probe fc_probe.cpp)
target_link_libraries(xvert_fc_probe PRIVATE xvert_rt xvert_udp xvert_link CLI11::CLI11)

foreach(tool xvert_gen_fc_params xvert_fc_emulator xvert_fc_probe)
  target_compile_options(${tool} PRIVATE ${XVERT_WARNINGS})
  set_target_properties(${tool} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${XVERT_CONTROLLERS_BIN})
endforeach()
