cmake_minimum_required(VERSION 3.25)
project(motif VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# ccache, when installed, makes rebuilds in other clones and work trees cheap.
find_program(MOTIF_CCACHE ccache)
if(MOTIF_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_C_COMPILER_LAUNCHER ${MOTIF_CCACHE})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${MOTIF_CCACHE})
endif()
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Where ../shared (robots, paper) lives; tests that need it are registered only when it exists.
set(MOTIF_SHARED_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared" CACHE PATH "shared/ folder beside the checkout")
get_filename_component(MOTIF_SHARED_DIR "${MOTIF_SHARED_DIR}" ABSOLUTE)

# ---- the seven product libraries (all from Debian 12) ----
find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
find_package(NLopt 2.7 CONFIG REQUIRED)
find_package(fcl 0.7 REQUIRED CONFIG)
find_package(urdfdom REQUIRED CONFIG)
pkg_check_modules(BULLET64 REQUIRED IMPORTED_TARGET bullet-float64)
find_package(CycloneDDS 0.10 REQUIRED)
# ---- support libraries ----
find_package(nlohmann_json 3.11 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

# Warnings for the project's own code only (third-party headers are SYSTEM includes).
add_library(motif_warnings INTERFACE)
target_compile_options(motif_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow $<$<COMPILE_LANGUAGE:CXX>:-Wnon-virtual-dtor>)

# Sanitizer and fuzzing switches (MOTIF_SANITIZE, MOTIF_FUZZ).
include(cmake/hardening.cmake)

# One library per folder, in dependency order.
add_subdirectory(idl)
add_subdirectory(model)
add_subdirectory(solver)
add_subdirectory(sim)
add_subdirectory(service)
add_subdirectory(bench)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
