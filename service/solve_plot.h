#pragma once
/// The plot of a `motif solve` result (SVG): per task component the demonstrations' μ ± 2σ
/// tube with the unoptimised and optimised task trajectories and the via-points; the
/// clearance along both trajectories against the required clearance; the cost per iteration.
#include <nlohmann/json.hpp>

#include <string>

namespace motif {

/// Writes the plot of `result` (SolveRequest's JSON) to `path`; throws InputError if the
/// result lacks the fields or the file cannot be written.
void WriteSolvePlot(const nlohmann::json& result, const std::string& path);

}  // namespace motif
