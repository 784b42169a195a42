#pragma once
// DDS isolation of one test process and everything it starts.
//
// Tests pick their domain ids from their pid, so two test processes (two ctest runs on one
// machine, a Release and a sanitizer build side by side, or ctest -j) can meet on one domain,
// and a `motif serve` of the one then answers the requests of the other. That is what the
// service is meant to do (any server on a domain may answer), but a test that compares the
// served result with a local one then compares two builds: the sanitizer run once failed
// BenchCli.ViaDdsAgreesWithLocalWorkers in the 8th digit that way, answered by the Release
// build's server of a clean-clone CI run beside it. Cyclone DDS ignores participants whose
// discovery tag differs, so a tag of the test's own keeps its traffic to itself; the children
// inherit it through the environment.
#include <cstdlib>
#include <string>
#include <unistd.h>

namespace motif::test {

/// Sets CYCLONEDDS_URI to the configuration file `xml` plus a discovery tag of this process.
inline void IsolateDds(const std::string& xml) {
  const std::string uri = "file://" + xml + ",<Discovery><Tag>motif-test-" + std::to_string(::getpid()) + "</Tag></Discovery>";
  ::setenv("CYCLONEDDS_URI", uri.c_str(), 1);
}

}  // namespace motif::test
