# DDS types and the Fast DDS wrapper.
#   xvert_msgs  code fastddsgen generates from xvert_msgs.idl at build time
#               (never committed); compiled without the project's warning
#               flags, its headers exported as SYSTEM.
#   xvert_dds   the thin wrapper (include/xvert/dds/participant.hpp) and the
#               topic names (include/xvert/msg/topics.hpp).
#   xvert_rig_config  the rig file (config/rig.yaml) and its DDS settings.
# The wrapper's test is registered by tests/CMakeLists.txt.
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_program(FASTDDSGEN_EXECUTABLE fastddsgen REQUIRED)

set(XVERT_IDL ${CMAKE_CURRENT_SOURCE_DIR}/xvert_msgs.idl)
set(XVERT_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(XVERT_GEN_SOURCES
  ${XVERT_GEN_DIR}/xvert_msgs.cxx
  ${XVERT_GEN_DIR}/xvert_msgsPubSubTypes.cxx
  ${XVERT_GEN_DIR}/xvert_msgsTypeObject.cxx
)
set(XVERT_GEN_HEADERS
  ${XVERT_GEN_DIR}/xvert_msgs.h
  ${XVERT_GEN_DIR}/xvert_msgsPubSubTypes.h
  ${XVERT_GEN_DIR}/xvert_msgsTypeObject.h
)
# fastddsgen needs its -d directory to exist beforehand.
add_custom_command(
  OUTPUT ${XVERT_GEN_SOURCES} ${XVERT_GEN_HEADERS}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${XVERT_GEN_DIR}
  COMMAND ${FASTDDSGEN_EXECUTABLE} -replace -typeobject -d ${XVERT_GEN_DIR} ${XVERT_IDL}
  DEPENDS ${XVERT_IDL}
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
  COMMENT "fastddsgen: generating the DDS types of xvert_msgs.idl"
  VERBATIM
)

add_library(xvert_msgs STATIC ${XVERT_GEN_SOURCES} ${XVERT_GEN_HEADERS})
target_include_directories(xvert_msgs SYSTEM PUBLIC ${XVERT_GEN_DIR})
target_include_directories(xvert_msgs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(xvert_msgs PUBLIC fastrtps fastcdr)

add_library(xvert_dds STATIC src/participant.cpp)
target_link_libraries(xvert_dds PUBLIC xvert_msgs xvert_rt)
target_compile_options(xvert_dds PRIVATE ${XVERT_WARNINGS})

# The rig file (config/rig.yaml) and the one place it becomes DDS settings
# (rig/include/xvert/rig/rig_config.hpp).
add_library(xvert_rig_config STATIC rig/src/rig_config.cpp)
target_include_directories(xvert_rig_config PUBLIC rig/include)
target_link_libraries(xvert_rig_config PUBLIC xvert_dds xvert_yaml)
target_compile_options(xvert_rig_config PRIVATE ${XVERT_WARNINGS})
