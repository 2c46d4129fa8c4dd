# drivers/: the FC link (ARCHITECTURE.md, "Parts"): the wire protocol codec,
# shared with the firmware, and the transports. Their tests are registered
# by tests/CMakeLists.txt ("link" block).
#
#   xvert_link  include/xvert/link/protocol.hpp, can_mapping.hpp, can_link.hpp,
#               cobs.hpp: the codec (spec: PROTOCOL.md), the CAN mapping, the
#               COBS framing over a byte stream (the PIL bench's UART). Header-only
#               and portable (no heap, no exceptions, no OS calls): the same
#               headers build for the Cortex-M0+ of the Nano 33 IoT.
#   xvert_udp   non-blocking UDP socket, peer filter, kernel rx timestamps on
#               CLOCK_MONOTONIC (udp_transport); user-space delay, jitter,
#               loss, duplication and reordering (impairment; no netem here).
#   xvert_can   SocketCAN transport, candump's log format and a candump log
#               as a frame source (candump_log, can_transport, candump_replay).
#   xvert_fc_link  the two-sided message link between server and FC over UDP
#               or CAN (message_link), and the candump log a CAN link writes
#               (candump_recorder): the server's and the FC emulator's.
#   apps/xvert_udp_impair    relay applying an Impairment each way
#   apps/xvert_udp_pingpong  bare UDP RTT baseline
add_library(xvert_link INTERFACE)
target_include_directories(xvert_link INTERFACE include)
target_compile_features(xvert_link INTERFACE cxx_std_20)

add_library(xvert_udp STATIC src/udp_transport.cpp src/impairment.cpp)
target_include_directories(xvert_udp PUBLIC include)
target_compile_options(xvert_udp PRIVATE ${XVERT_WARNINGS})

add_library(xvert_can STATIC src/candump_log.cpp src/can_transport.cpp src/candump_replay.cpp)
target_include_directories(xvert_can PUBLIC include)
target_link_libraries(xvert_can PUBLIC xvert_link)
target_compile_options(xvert_can PRIVATE ${XVERT_WARNINGS})

add_library(xvert_fc_link STATIC src/message_link.cpp src/candump_recorder.cpp)
target_link_libraries(xvert_fc_link PUBLIC xvert_udp xvert_can xvert_rt)
target_compile_options(xvert_fc_link PRIVATE ${XVERT_WARNINGS})

foreach(app xvert_udp_impair xvert_udp_pingpong)
  add_executable(${app} apps/${app}.cpp apps/stop_signal_fd.cpp)
  target_link_libraries(${app} PRIVATE xvert_udp xvert_rt CLI11::CLI11)
  target_compile_options(${app} PRIVATE ${XVERT_WARNINGS})
endforeach()
