# Interoperability with a second DDS implementation: Eclipse Cyclone DDS from
# Debian (cyclonedds-dev: library, headers, CMake package; cyclonedds-tools:
# idlc) reads the rig's topics as Fast DDS writes them. Added by
# tests/CMakeLists.txt only when both are found (otherwise a test that
# reports the skip and why).
#
# idlc generates C types from the project's IDL into the build tree at build
# time; the generated code is never committed. It is compiled without the
# project's warning flags (it is not ours); cyclone_reader.c with them.
enable_language(C)

set(XVERT_CYCLONE_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen)
add_custom_command(
  OUTPUT ${XVERT_CYCLONE_GEN_DIR}/xvert_msgs.c ${XVERT_CYCLONE_GEN_DIR}/xvert_msgs.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${XVERT_CYCLONE_GEN_DIR}
  COMMAND ${XVERT_CYCLONE_IDLC} -Wno-implicit-extensibility -o ${XVERT_CYCLONE_GEN_DIR} ${PROJECT_SOURCE_DIR}/idl/xvert_msgs.idl
  DEPENDS ${PROJECT_SOURCE_DIR}/idl/xvert_msgs.idl
  COMMENT "idlc (Cyclone DDS): generating C types of xvert_msgs.idl"
  VERBATIM
)
add_library(xvert_cyclone_msgs STATIC ${XVERT_CYCLONE_GEN_DIR}/xvert_msgs.c)
target_include_directories(xvert_cyclone_msgs SYSTEM PUBLIC ${XVERT_CYCLONE_GEN_DIR})
target_link_libraries(xvert_cyclone_msgs PUBLIC CycloneDDS::ddsc)

add_executable(xvert_cyclone_reader cyclone_reader.c)
target_link_libraries(xvert_cyclone_reader PRIVATE xvert_cyclone_msgs)
target_compile_options(xvert_cyclone_reader PRIVATE ${XVERT_WARNINGS})
set_target_properties(xvert_cyclone_reader PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON)

add_test(NAME interop.cyclone_reads_fast_dds
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cyclone_interop.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR}
                 $<TARGET_FILE:xvert_cyclone_reader>)
set_tests_properties(interop.cyclone_reads_fast_dds PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 RUN_SERIAL TRUE)

# The read-only path of a Cyclone reader into a rig with DDS Security on:
# only the topics the lab leaves without access control (hil_server/README.md,
# "DDS Security").
add_test(NAME interop.cyclone_reads_secure_rig
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cyclone_secure.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR}
                 $<TARGET_FILE:xvert_cyclone_reader>)
set_tests_properties(interop.cyclone_reads_secure_rig PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 RUN_SERIAL TRUE)
