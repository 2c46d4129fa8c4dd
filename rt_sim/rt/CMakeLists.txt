# xvert_rt: the generic real-time library (xvert::rt): clocks, periodic
# timer, SCHED_FIFO / mlockall / affinity, SPSC queue, latency histogram
# (and its JSON form), sequence accounting, rotating files, soak summary
# lines, stop signal (a flag, or a watcher thread), process memory, run
# metadata. A leaf: libc and pthread only (zlib, optional, to read
# /proc/config.gz for the preemption model).
find_package(Threads REQUIRED)
add_library(xvert_rt STATIC
  src/latency_histogram.cpp
  src/latency_json.cpp
  src/periodic_timer.cpp
  src/realtime.cpp
  src/run_metadata.cpp
  src/stop_signal.cpp
  src/stop_signal_watcher.cpp
  src/rotating_file.cpp
  src/soak_lines.cpp
  src/process_memory.cpp
)
target_include_directories(xvert_rt PUBLIC include)
target_link_libraries(xvert_rt PUBLIC Threads::Threads)
target_compile_options(xvert_rt PRIVATE ${XVERT_WARNINGS})
# The revision recorded in every run's metadata (at configure time).
execute_process(COMMAND git -C ${PROJECT_SOURCE_DIR} describe --always --dirty --abbrev=12
                OUTPUT_VARIABLE XVERT_GIT_REVISION OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT XVERT_GIT_REVISION)
  set(XVERT_GIT_REVISION unknown)
endif()
set_source_files_properties(src/run_metadata.cpp PROPERTIES
                            COMPILE_DEFINITIONS XVERT_GIT_REVISION="${XVERT_GIT_REVISION}")
find_package(ZLIB QUIET)
if(ZLIB_FOUND)
  target_link_libraries(xvert_rt PRIVATE ZLIB::ZLIB)
  target_compile_definitions(xvert_rt PRIVATE XVERT_RT_HAVE_ZLIB)
endif()
