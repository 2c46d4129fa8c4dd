# Processor-in-the-loop (README.md beside this file): the host side of the
# bench. The image itself (startup.cpp, pil_fc.cpp, nrf51.hpp, microbit.ld)
# is cross-compiled by scripts/pil_image.sh, not by this build; the host
# tools are built when the ARM cross compiler that makes the image is there.
# Added by the top level after controllers/emulator; the binaries go to
# ${CMAKE_BINARY_DIR}/controllers/.
find_program(XVERT_ARM_CXX arm-none-eabi-g++)
if(NOT XVERT_ARM_CXX)
  message(STATUS "arm-none-eabi-g++ not found: the processor-in-the-loop bridge is not built")
  return()
endif()

add_executable(xvert_pil_bridge pil_bridge.cpp)
target_link_libraries(xvert_pil_bridge PRIVATE xvert_rt xvert_udp xvert_link CLI11::CLI11)

add_executable(xvert_fc_replay fc_replay.cpp)
target_link_libraries(xvert_fc_replay PRIVATE xvert_udp xvert_link CLI11::CLI11)

foreach(tool xvert_pil_bridge xvert_fc_replay)
  target_compile_options(${tool} PRIVATE ${XVERT_WARNINGS})
  set_target_properties(${tool} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/controllers)
endforeach()
