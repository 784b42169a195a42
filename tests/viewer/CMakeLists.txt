# motif view: the command and its page (view_cli.cc), and the page in headless Chromium
# (view_browser.cc, registered only when chromium is installed; .ci/setup installs it).
# Both read one stack_obstacle result, solved once by the fixture test viewer.solve.
set(MOTIF_VIEWER_RESULT ${CMAKE_CURRENT_BINARY_DIR}/stack_obstacle.result.json)
# The request's 60 s solver time limit scales with the sanitizers' slowdown like every other
# test budget (tests/support/time_scale.h).
math(EXPR MOTIF_VIEWER_TIME_LIMIT "60 * ${MOTIF_TEST_TIME_SCALE}")
math(EXPR MOTIF_VIEWER_TIMEOUT "300 * ${MOTIF_TEST_TIME_SCALE}")
add_test(NAME viewer.solve
         COMMAND motif solve ${PROJECT_SOURCE_DIR}/service/requests/stack_obstacle.json
                 --time-limit ${MOTIF_VIEWER_TIME_LIMIT} -o ${MOTIF_VIEWER_RESULT})
set_tests_properties(viewer.solve PROPERTIES FIXTURES_SETUP motif_viewer_result TIMEOUT ${MOTIF_VIEWER_TIMEOUT})
# Its execution record (motif execute --record) is made by the first test that needs it; when
# motif execute cannot make one, the record tests are skipped (they test the viewer, not the
# simulation).
set(MOTIF_VIEWER_RECORD ${CMAKE_CURRENT_BINARY_DIR}/stack_obstacle.record.json)

add_executable(test_viewer_view_cli view_cli.cc)
target_link_libraries(test_viewer_view_cli PRIVATE motif_viewer motif_test_support motif_warnings GTest::gtest GTest::gtest_main)
target_compile_definitions(test_viewer_view_cli PRIVATE MOTIF_VIEWER_RESULT="${MOTIF_VIEWER_RESULT}"
                                                          MOTIF_VIEWER_RECORD="${MOTIF_VIEWER_RECORD}")
add_dependencies(test_viewer_view_cli motif)
gtest_discover_tests(test_viewer_view_cli DISCOVERY_MODE PRE_TEST TEST_PREFIX "viewer."
                     PROPERTIES TIMEOUT ${MOTIF_VIEWER_TIMEOUT} FIXTURES_REQUIRED motif_viewer_result)

find_program(MOTIF_CHROMIUM chromium)
find_package(PNG)
if(MOTIF_CHROMIUM AND PNG_FOUND)
  add_executable(test_viewer_view_browser view_browser.cc)
  target_link_libraries(test_viewer_view_browser PRIVATE motif_viewer motif_test_support motif_warnings PNG::PNG
                                                         GTest::gtest GTest::gtest_main)
  target_compile_definitions(test_viewer_view_browser PRIVATE MOTIF_VIEWER_RESULT="${MOTIF_VIEWER_RESULT}"
                                                              MOTIF_VIEWER_RECORD="${MOTIF_VIEWER_RECORD}"
                                                              MOTIF_CHROMIUM="${MOTIF_CHROMIUM}")
  add_dependencies(test_viewer_view_browser motif)
  # One process: the test suite shares one chromium run.
  add_test(NAME viewer.browser COMMAND test_viewer_view_browser)
  set_tests_properties(viewer.browser PROPERTIES TIMEOUT ${MOTIF_VIEWER_TIMEOUT} FIXTURES_REQUIRED motif_viewer_result)
else()
  message(STATUS "motif: chromium or libpng not found; the viewer's browser test is not registered")
endif()
