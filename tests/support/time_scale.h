#pragma once
// Wall-clock budgets of the tests, scaled in sanitized builds.
//
// MOTIF_TEST_TIME_SCALE is set by tests/CMakeLists.txt: 1 in ordinary builds, 10 with
// MOTIF_SANITIZE (.ci/sanitize). AddressSanitizer + UndefinedBehaviorSanitizer make motif several
// times slower, and a sanitizer run shares the machine with ctest -j: the last unscaled run failed
// 15 tests on wall-clock budgets alone (solver time limits, paced experiments, a deadline
// tolerance, ctest's timeout) and on nothing the sanitizers reported. So every wall-clock budget
// a test sets — the solver time limit of its requests, how long it waits for a process, the
// pacing of a paced experiment (simulated seconds per wall second divided by it), a timing
// tolerance — is multiplied by kTimeScale, and ctest's TIMEOUT alike. What a test asserts
// about results stays the same.
#ifndef MOTIF_TEST_TIME_SCALE
#define MOTIF_TEST_TIME_SCALE 1
#endif

namespace motif::test {

inline constexpr double kTimeScale = MOTIF_TEST_TIME_SCALE;

/// `seconds` of wall clock in this build.
inline constexpr double Scaled(double seconds) { return seconds * kTimeScale; }

}  // namespace motif::test
