cmake_minimum_required(VERSION 3.22)
project(aero_control LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)
# CI builds with every warning an error (tools/aero build with AERO_WERROR=1): a warning
# that lands is one a new user sees on the first build's screen.
option(AERO_WARNINGS_AS_ERRORS "every compiler warning is an error" OFF)
if(AERO_WARNINGS_AS_ERRORS)
  add_compile_options(-Werror)
endif()
# Every program a run and the tools use, without the tests: what `tools/aero run` builds.
add_custom_target(programs)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Protobuf REQUIRED)
find_package(spdlog REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(GTest REQUIRED)
find_package(OpenSSL 3 REQUIRED)  # the DDS-Security files are checked before DDS sees them
find_package(ZLIB REQUIRED)  # the run log's per-record CRC-32
find_package(Threads REQUIRED)  # the self-tuning controller designs on a thread of its own
find_program(FASTDDSGEN fastddsgen REQUIRED)

include(GNUInstallDirs)
enable_testing()

add_subdirectory(idl)
add_subdirectory(common)
add_subdirectory(services)
add_subdirectory(tools/cli)
add_subdirectory(deploy)
add_subdirectory(tests)
