#pragma once
// Wall-clock budgets of the tests, scaled in sanitized builds.
//
// MOTIF_TEST_TIME_SCALE is set by tests/CMakeLists.txt: 1 in ordinary builds, 10 with
// MOTIF_SANITIZE (.ci/sanitize). AddressSanitizer + UndefinedBehaviorSanitizer make motif several
// times slower, and a sanitizer run shares the machine with ctest -j: the last unscaled run failed
// 15 tests on wall-clock budgets alone (solver time limits, paced experiments, a deadline
// tolerance, ctest's timeout) and on nothing the sanitizers reported. So every wall-clock budget
// a test sets — the solver time limit of its requests, how long it waits for a process, the
// pacing of a paced experiment (see kPaceScale below), a timing
// tolerance — is multiplied by kTimeScale, and ctest's TIMEOUT alike. What a test asserts
// about results stays the same.
#ifndef MOTIF_TEST_TIME_SCALE
#define MOTIF_TEST_TIME_SCALE 1
#endif

namespace motif::test {

inline constexpr double kTimeScale = MOTIF_TEST_TIME_SCALE;

/// `seconds` of wall clock in this build.
inline constexpr double Scaled(double seconds) { return seconds * kTimeScale; }

/// How much slower a solve (and one cost evaluation) is in this build: a sanitized solve is about
/// 30 times a Release one, not 10 (stack_obstacle's: 19.2 s against 0.6 s on an idle machine,
/// 53-64 s beside other builds). For budgets that are made of evaluations: a solver deadline
/// and the server's margins before it (ServiceTest.DeadlineWithin50ms).
inline constexpr double kSolveScale = kTimeScale > 1 ? 3 * kTimeScale : 1;

/// The factor by which a paced experiment's --speed (simulated s per wall s) is divided. The
/// reach that precedes an imitation lasts as long as the optimisation may take, so it scales
/// like a solve: with kTimeScale alone the sanitizer run's paced experiments got their answers
/// after the reach, held, and placed 11-12 mm off against 10 mm.
inline constexpr double kPaceScale = kSolveScale;

}  // namespace motif::test
