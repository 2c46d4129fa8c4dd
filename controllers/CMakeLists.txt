# Portable flight-control code: estimators, filters, velocity law, BNC, NDI,
# INDI, mixer. Float only, no heap, no exceptions, no RTTI, no OS calls: the
# same sources cross-compile for the Cortex-M0+ of the Nano 33 IoT
# (scripts/firmware_size.sh).
add_library(xvert_ctrl STATIC
  src/control_model.cpp
  src/discrete_filter.cpp
  src/madgwick.cpp
  src/vertical_estimator.cpp
  src/bnc.cpp
  src/ndi_indi.cpp
  src/flight_controller.cpp
)
target_include_directories(xvert_ctrl PUBLIC include)
target_compile_options(xvert_ctrl PRIVATE ${XVERT_WARNINGS} -fno-exceptions -fno-rtti -Wdouble-promotion)

# ---- Host tools around the portable code: the FC emulator (the same
# FlightController behind the FC-link protocol, over UDP), its test client,
# and the generator of the firmware's parameter header.
# controllers/ is added before rt_sim/ and drivers/, so xvert_sim, xvert_rt,
# xvert_link and xvert_udp do not exist yet when this file is read: the
# targets are declared at the end of the top-level directory (cmake_language
# DEFER), where `if(TARGET ...)` sees them. The binaries go to
# ${CMAKE_BINARY_DIR}/controllers/ all the same.
function(xvert_controllers_host_tools)
  set(src ${PROJECT_SOURCE_DIR}/controllers/emulator)
  set(bin ${CMAKE_BINARY_DIR}/controllers)
  find_package(CLI11 REQUIRED)

  add_executable(xvert_gen_fc_params ${src}/gen_fc_params.cpp)
  target_link_libraries(xvert_gen_fc_params PRIVATE xvert_sim CLI11::CLI11)
  target_compile_definitions(xvert_gen_fc_params PRIVATE XVERT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_compile_options(xvert_gen_fc_params PRIVATE ${XVERT_WARNINGS})
  set_target_properties(xvert_gen_fc_params PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${bin})

  if(TARGET xvert_udp AND TARGET xvert_link)
    add_executable(xvert_fc_emulator ${src}/fc_emulator.cpp)
    target_link_libraries(xvert_fc_emulator PRIVATE xvert_sim xvert_rt xvert_udp xvert_can xvert_link CLI11::CLI11)
    target_compile_definitions(xvert_fc_emulator PRIVATE XVERT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    target_compile_options(xvert_fc_emulator PRIVATE ${XVERT_WARNINGS})
    set_target_properties(xvert_fc_emulator PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${bin})

    add_executable(xvert_fc_probe ${src}/fc_probe.cpp)
    target_link_libraries(xvert_fc_probe PRIVATE xvert_rt xvert_udp xvert_link CLI11::CLI11)
    target_compile_options(xvert_fc_probe PRIVATE ${XVERT_WARNINGS})
    set_target_properties(xvert_fc_probe PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${bin})
  else()
    message(STATUS "xvert_fc_emulator, xvert_fc_probe: not built (no xvert_udp / xvert_link target yet)")
  endif()
endfunction()
cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL xvert_controllers_host_tools)
