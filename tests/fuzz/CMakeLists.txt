# Fuzz targets, one per parser: request, scene, URDF, demonstration CSV, primitive.
#
# With clang and libFuzzer (MOTIF_HAVE_LIBFUZZER, cmake/hardening.cmake) each target is a
# libFuzzer binary (-fsanitize=fuzzer); configure with -DMOTIF_FUZZ=ON to instrument the
# parsers too (coverage-guided; .ci/sanitize does, with ASan + UBSan). With another compiler
# they link tests/fuzz/standalone_driver.cc instead: the corpus plus seeded blind mutations.
#
# Seeds: the shipped files (copied into the build tree at configure time) and the small
# inputs in tests/fuzz/corpus/<target>/. ctest runs each target for a fixed number of runs
# (fuzz.<target>); README.md shows the longer command.
set(MOTIF_FUZZ_TARGETS request scene urdf csv primitive)
# Runs per target in ctest: about 3 s each in a Release (GCC, standalone driver) build on this
# machine under load; .ci/sanitize takes a quarter of them (MOTIF_FUZZ_RUNS_PERCENT).
set(MOTIF_FUZZ_RUNS_request 2000)
set(MOTIF_FUZZ_RUNS_scene 4000)
set(MOTIF_FUZZ_RUNS_urdf 1500)
set(MOTIF_FUZZ_RUNS_csv 8000)
set(MOTIF_FUZZ_RUNS_primitive 500)
set(MOTIF_FUZZ_RUNS_PERCENT 100 CACHE STRING "percentage of the fuzz runs above that ctest makes (e.g. 20 in a slow sanitizer build)")

set(seeds_request ${PROJECT_SOURCE_DIR}/service/requests/bimanual_stack.json
                  ${PROJECT_SOURCE_DIR}/service/requests/rotate_box.json
                  ${PROJECT_SOURCE_DIR}/service/requests/stack_left.json
                  ${PROJECT_SOURCE_DIR}/service/requests/stack_obstacle.json)
file(GLOB seeds_scene ${PROJECT_SOURCE_DIR}/model/assets/scenes/*.json ${PROJECT_SOURCE_DIR}/tests/data/scenes/*.json)
set(seeds_urdf ${PROJECT_SOURCE_DIR}/model/assets/humanoid.urdf)
file(GLOB seeds_csv ${PROJECT_SOURCE_DIR}/tests/data/learning/*.csv)
file(GLOB seeds_primitive ${PROJECT_SOURCE_DIR}/service/requests/*.primitive.json)

foreach(t ${MOTIF_FUZZ_TARGETS})
  set(exe fuzz_${t})
  add_executable(${exe} ${t}_fuzz.cc)
  target_link_libraries(${exe} PRIVATE motif_service motif_test_support motif_warnings)
  if(MOTIF_HAVE_LIBFUZZER)
    target_compile_options(${exe} PRIVATE -fsanitize=fuzzer)
    target_link_options(${exe} PRIVATE -fsanitize=fuzzer)
  else()
    target_sources(${exe} PRIVATE standalone_driver.cc)
  endif()

  set(seed_dir ${CMAKE_CURRENT_BINARY_DIR}/seeds/${t})
  file(REMOVE_RECURSE ${seed_dir})
  file(MAKE_DIRECTORY ${seed_dir})
  file(COPY ${seeds_${t}} DESTINATION ${seed_dir})
  set(scratch ${CMAKE_CURRENT_BINARY_DIR}/scratch/${t})
  math(EXPR runs "${MOTIF_FUZZ_RUNS_${t}} * ${MOTIF_FUZZ_RUNS_PERCENT} / 100")
  # libFuzzer writes new inputs into its first corpus directory: a scratch one, emptied first.
  add_test(NAME fuzz.${t}
           COMMAND sh -c "rm -rf \"$1\" && mkdir -p \"$1\" \"$2\" && shift 2 && exec \"$@\""
                   fuzz ${scratch} ${CMAKE_CURRENT_BINARY_DIR}/artifacts
                   $<TARGET_FILE:${exe}> -runs=${runs} -seed=1 -timeout=30 -rss_limit_mb=3072
                   -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/artifacts/${t}-
                   ${scratch} ${seed_dir} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t})
  set_tests_properties(fuzz.${t} PROPERTIES TIMEOUT 600 LABELS fuzz)
endforeach()
