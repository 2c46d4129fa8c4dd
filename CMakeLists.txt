cmake_minimum_required(VERSION 3.20)
project(xvert_hitl VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

option(XVERT_WERROR "Treat warnings as errors in project code" ON)
set(XVERT_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
if(XVERT_WERROR)
  list(APPEND XVERT_WARNINGS -Werror)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)

enable_testing()

add_subdirectory(controllers)
add_subdirectory(rt_sim)
add_subdirectory(tests)
