find_package(GTest REQUIRED)
include(GoogleTest)

# Every tests/**/<name>_test.cc is its own executable, so ctest -j runs them in parallel.
# Tests under tests/robots/ read ../shared/robots and are registered only when it is present.
file(GLOB_RECURSE MOTIF_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
if(NOT EXISTS "${MOTIF_SHARED_DIR}/robots")
  message(STATUS "motif: ${MOTIF_SHARED_DIR}/robots not found; reference-robot tests are not registered")
  list(FILTER MOTIF_TEST_SOURCES EXCLUDE REGEX "/tests/robots/")
endif()

# Wall-clock budgets of the tests (tests/support/time_scale.h): ×10 under the sanitizers.
set(MOTIF_TEST_TIME_SCALE 1)
if(MOTIF_SANITIZE)
  set(MOTIF_TEST_TIME_SCALE 10)
endif()
math(EXPR MOTIF_TEST_TIMEOUT "600 * ${MOTIF_TEST_TIME_SCALE}")

add_library(motif_test_support INTERFACE)
target_include_directories(motif_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(motif_test_support INTERFACE
  MOTIF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  MOTIF_SHARED_DIR="${MOTIF_SHARED_DIR}"
  MOTIF_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  MOTIF_EXE="$<TARGET_FILE:motif>"
  MOTIF_TEST_TIME_SCALE=${MOTIF_TEST_TIME_SCALE})

foreach(src ${MOTIF_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  file(RELATIVE_PATH rel ${CMAKE_CURRENT_SOURCE_DIR} ${src})
  get_filename_component(dir ${rel} DIRECTORY)
  string(REPLACE "/" "_" prefix "${dir}")
  set(target "test_${prefix}_${name}")
  add_executable(${target} ${src})
  target_link_libraries(${target} PRIVATE motif_service motif_test_support motif_warnings GTest::gtest GTest::gtest_main Threads::Threads)
  add_dependencies(${target} motif)
  gtest_discover_tests(${target} DISCOVERY_MODE PRE_TEST TEST_PREFIX "${prefix}." PROPERTIES TIMEOUT ${MOTIF_TEST_TIMEOUT})
endforeach()
add_subdirectory(fuzz)

# tests/viewer registers its own tests (they share one solved result through a CTest fixture,
# and the browser test needs chromium).
add_subdirectory(viewer)
