# All benchmarks live in one Google Benchmark executable, motif_bench.
find_package(benchmark REQUIRED)
# Bench-only peer: Orocos KDL (liborocos-kdl-dev). The KDL tree is built from the same
# urdfdom parse in bench/ (Debian's kdl_parser drags in ROS 2's ament CMake).
find_package(orocos_kdl QUIET)
file(GLOB MOTIF_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
if(NOT MOTIF_BENCH_SOURCES)
  return()
endif()
add_executable(motif_bench ${MOTIF_BENCH_SOURCES})
target_link_libraries(motif_bench PRIVATE motif_service motif_warnings benchmark::benchmark benchmark::benchmark_main)
target_compile_definitions(motif_bench PRIVATE MOTIF_SHARED_DIR="${MOTIF_SHARED_DIR}" MOTIF_SOURCE_DIR_BENCH="${PROJECT_SOURCE_DIR}")
if(orocos_kdl_FOUND)
  target_include_directories(motif_bench SYSTEM PRIVATE ${orocos_kdl_INCLUDE_DIRS})
  target_link_libraries(motif_bench PRIVATE ${orocos_kdl_LIBRARIES} urdfdom::urdfdom_model)
  target_compile_definitions(motif_bench PRIVATE MOTIF_HAVE_KDL=1)
endif()
set_target_properties(motif_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
