# The X-Vert plant, sensors, references, metrics and the batch closed loop.
# Pure model code: no clocks, threads or DDS here.
add_library(xvert_sim STATIC
  src/model.cpp
  src/sensors.cpp
  src/maneuver.cpp
  src/trim.cpp
  src/metrics.cpp
  src/closed_loop.cpp
  src/simulator.cpp
  src/experiment.cpp
)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/config_io.cpp)
  target_sources(xvert_sim PRIVATE src/config_io.cpp)
endif()
target_include_directories(xvert_sim PUBLIC include)
target_link_libraries(xvert_sim PUBLIC xvert_ctrl Eigen3::Eigen yaml-cpp)
target_compile_options(xvert_sim PRIVATE ${XVERT_WARNINGS})

find_package(CLI11 REQUIRED)
foreach(app scratch xvert_batch xvert_trim)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/apps/${app}.cpp)
    add_executable(${app} apps/${app}.cpp)
    target_link_libraries(${app} PRIVATE xvert_sim CLI11::CLI11)
    target_compile_definitions(${app} PRIVATE XVERT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    target_compile_options(${app} PRIVATE ${XVERT_WARNINGS})
  endif()
endforeach()
