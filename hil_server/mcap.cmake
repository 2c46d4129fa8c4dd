# MCAP recording (hil_server/README.md, "MCAP recording"), included by
# hil_server/CMakeLists.txt:
#   xvert_mcap          the MCAP writer, from the spec (src/mcap_writer.cpp):
#                       no DDS, no rig types
#   xvert_mcap_rec      the rig's recording: topics as omgidl/cdr channels,
#                       the latency log as a JSON channel, rotation, its
#                       writer thread (src/mcap_recorder.cpp); the IDL text
#                       is embedded from a header generated here
# Their tests are registered by tests/CMakeLists.txt ("mcap" block).
add_library(xvert_mcap STATIC src/mcap_writer.cpp)
target_include_directories(xvert_mcap PUBLIC include)
target_compile_options(xvert_mcap PRIVATE ${XVERT_WARNINGS})

# The schema text: idl/xvert_msgs.idl as a C++ raw string. Re-generated at
# configure time, and CMake re-configures when the IDL changes.
set(XVERT_IDL_PATH ${PROJECT_SOURCE_DIR}/idl/xvert_msgs.idl)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${XVERT_IDL_PATH})
file(READ ${XVERT_IDL_PATH} XVERT_IDL_TEXT)
string(FIND "${XVERT_IDL_TEXT}" ")xvert_idl\"" XVERT_IDL_DELIM)
if(NOT XVERT_IDL_DELIM EQUAL -1)
  message(FATAL_ERROR "${XVERT_IDL_PATH} contains the raw-string delimiter of src/xvert_msgs_idl.hpp.in")
endif()
configure_file(src/xvert_msgs_idl.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/gen/xvert_msgs_idl.hpp @ONLY)

add_library(xvert_mcap_rec STATIC src/mcap_recorder.cpp)
target_include_directories(xvert_mcap_rec PUBLIC include PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/gen)
target_link_libraries(xvert_mcap_rec PUBLIC xvert_mcap xvert_dds xvert_monitor Threads::Threads)
target_compile_options(xvert_mcap_rec PRIVATE ${XVERT_WARNINGS})
target_link_libraries(xvert_hil_monitor PRIVATE xvert_mcap_rec)

# ===========================================================================
# xvert_foxglove_bridge: the rig's topics over the Foxglove WebSocket
# protocol (README, "Foxglove: live"). WebSocket++ (Debian
# libwebsocketpp-dev) over standalone Asio (libasio-dev), nlohmann JSON
# (nlohmann-json3-dev). WebSocket++ 0.8.2 does not compile as C++20, so the
# server is a C++17 library of its own behind a header without its types.
# ===========================================================================
find_package(websocketpp CONFIG QUIET)
find_package(nlohmann_json 3 CONFIG QUIET)
find_path(XVERT_ASIO_INCLUDE_DIR asio.hpp)
if(websocketpp_FOUND AND nlohmann_json_FOUND AND XVERT_ASIO_INCLUDE_DIR)
  add_library(xvert_foxglove_ws STATIC src/foxglove_ws.cpp)
  target_include_directories(xvert_foxglove_ws PUBLIC include)
  target_include_directories(xvert_foxglove_ws SYSTEM PRIVATE ${XVERT_ASIO_INCLUDE_DIR})
  target_compile_definitions(xvert_foxglove_ws PRIVATE ASIO_STANDALONE _WEBSOCKETPP_CPP11_STL_)
  target_link_libraries(xvert_foxglove_ws PRIVATE websocketpp::websocketpp nlohmann_json::nlohmann_json
                        PUBLIC Threads::Threads)
  set_target_properties(xvert_foxglove_ws PROPERTIES CXX_STANDARD 17)
  target_compile_options(xvert_foxglove_ws PRIVATE ${XVERT_WARNINGS})

  add_executable(xvert_foxglove_bridge apps/xvert_foxglove_bridge.cpp apps/observer_dds.cpp apps/fastdds_log.cpp)
  target_link_libraries(xvert_foxglove_bridge PRIVATE xvert_foxglove_ws xvert_mcap_rec xvert_monitor xvert_dds
                        xvert_rig_config xvert_rt CLI11::CLI11)
  target_compile_options(xvert_foxglove_bridge PRIVATE ${XVERT_WARNINGS})
  target_compile_definitions(xvert_foxglove_bridge PRIVATE XVERT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

else()
  message(STATUS "xvert_foxglove_bridge not built: needs libwebsocketpp-dev, libasio-dev, nlohmann-json3-dev")
endif()
