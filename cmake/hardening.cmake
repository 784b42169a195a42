# Hardening build switches (issue 9); included from the root CMakeLists.txt before the folders.
#
# MOTIF_SANITIZE=ON   AddressSanitizer + UndefinedBehaviorSanitizer for everything (.ci/sanitize).
#                     Undefined behaviour stops the process (-fno-sanitize-recover), so a test
#                     that triggers it fails.
# MOTIF_FUZZ=ON       (clang only) libFuzzer coverage instrumentation for all of motif's code, so
#                     the fuzz targets in tests/fuzz/ are guided by the parsers' branches. Without
#                     it the fuzz targets still build (clang: libFuzzer driver; other compilers:
#                     the replay-and-mutate driver tests/fuzz/standalone_driver.cc).
option(MOTIF_SANITIZE "build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MOTIF_FUZZ "clang: instrument all code for libFuzzer (tests/fuzz)" OFF)

if(MOTIF_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

set(MOTIF_HAVE_LIBFUZZER OFF)
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  include(CheckCXXSourceCompiles)
  set(CMAKE_REQUIRED_FLAGS "-fsanitize=fuzzer")
  check_cxx_source_compiles(
    "#include <cstddef>\n#include <cstdint>\nextern \"C\" int LLVMFuzzerTestOneInput(const uint8_t*, size_t) { return 0; }"
    MOTIF_LIBFUZZER_LINKS)
  unset(CMAKE_REQUIRED_FLAGS)
  if(MOTIF_LIBFUZZER_LINKS)
    set(MOTIF_HAVE_LIBFUZZER ON)
  endif()
endif()
if(MOTIF_FUZZ)
  if(NOT MOTIF_HAVE_LIBFUZZER)
    message(FATAL_ERROR "MOTIF_FUZZ=ON needs clang with libFuzzer (-fsanitize=fuzzer); configure with CXX=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
  add_link_options(-fsanitize=fuzzer-no-link)
endif()
