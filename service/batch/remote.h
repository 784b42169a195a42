#pragma once
/// `motif bench --via-dds`: the runs go to `motif serve` workers on a DDS domain (the service's
/// C++ client, service/dds/client.h), so a benchmark spreads over every server on the domain.
/// At most `jobs` runs are in flight at once. Each answer is re-checked here (CheckResult on a
/// session built from the same request), so success means the same as for local runs. A run
/// without an answer within its watchdog is cancelled and recorded "failed". Multi-start
/// variants are not sent (the service solves from the primitive mean): InputError.
#include "service/batch/runner.h"

#include <nlohmann/json.hpp>

#include <functional>
#include <string>
#include <vector>

namespace motif::batch {

struct RemoteRun {
  MovementRequest request;   ///< as the variant solves it (ApplyVariant)
  std::string variant;
  int repeat = 0;
  double watchdog_s = 600;
};

/// Throws InputError when no server is found on `domain` within `wait_s`.
std::vector<nlohmann::json> RunRemote(const std::vector<RemoteRun>& runs, int domain, int jobs, double wait_s,
                                      const PoolOptions& callbacks);

}  // namespace motif::batch
