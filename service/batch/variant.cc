#include "service/batch/variant.h"

#include "model/error.h"
#include "model/json_input.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <random>
#include <set>
#include <sstream>

namespace motif::batch {
namespace {

long long ParseInteger(const std::string& text, const std::string& what, long long lo, long long hi) {
  long long v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size() || v < lo || v > hi)
    throw InputError(what + ": expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got '" +
                     text + "'");
  return v;
}

double ParseReal(const std::string& text, const std::string& what, double lo, double hi) {
  double v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size() || !std::isfinite(v) || v < lo || v > hi)
    throw InputError(what + ": expected a number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got '" +
                     text + "'");
  return v;
}

std::vector<std::string> SplitSlash(const std::string& s) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const auto p = s.find('/', start);
    out.push_back(s.substr(start, p == std::string::npos ? std::string::npos : p - start));
    if (p == std::string::npos) break;
    start = p + 1;
  }
  return out;
}

}  // namespace

Variant ParseVariant(const std::string& spec) {
  const std::string where = "solver variant '" + spec + "'";
  const std::vector<std::string> parts = SplitSlash(spec);
  Variant v;
  v.name = spec;
  v.spec = spec;
  if (parts[0].empty()) throw InputError(where + ": expected a backend name before the first '/'");
  v.backend = opt::CanonicalBackendName(parts[0]);
  for (std::size_t i = 1; i < parts.size(); ++i) {
    const std::string& m = parts[i];
    if (m.empty()) throw InputError(where + ": empty modifier (expected fd, adjoint, starts=N, iterations=N, spread=F "
                                    "or OPTION=VALUE)");
    const auto eq = m.find('=');
    if (eq == std::string::npos) {
      if (m == "fd") v.gradient = opt::GradientMode::kFiniteDifference;
      else if (m == "adjoint") v.gradient = opt::GradientMode::kAdjoint;
      else
        throw InputError(where + ": unknown modifier '" + m + "' (expected fd, adjoint, starts=N, iterations=N, "
                         "spread=F or OPTION=VALUE)");
      continue;
    }
    const std::string key = m.substr(0, eq), value = m.substr(eq + 1);
    if (key.empty() || value.empty()) throw InputError(where + ": modifier '" + m + "': expected NAME=VALUE");
    if (key == "starts") v.starts = static_cast<int>(ParseInteger(value, where + ": starts", 1, 1000));
    else if (key == "iterations") v.max_iterations = static_cast<int>(ParseInteger(value, where + ": iterations", 1, 1000000));
    else if (key == "spread") v.spread = ParseReal(value, where + ": spread", 0.0, 1.0);
    else v.options[key] = value;
  }
  return v;
}

std::map<std::string, Variant> LoadVariantFile(const std::string& path) {
  // Regular files only, size-capped, depth and number limits (model/json_input.h).
  const nlohmann::json j = LoadJsonFile(path, "variants file");
  if (!j.is_object()) throw InputError(path + ": expected an object {name: {\"spec\": ..., \"description\": ...}}");
  std::map<std::string, Variant> out;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string where = path + ": \"" + it.key() + "\"";
    if (it.key().empty() || it.key().find_first_of(",/ \t") != std::string::npos || it.key() == "all")
      throw InputError(where + ": a variant name must be non-empty, not 'all', without ',', '/' or blanks");
    if (!it->is_object() || !it->contains("spec") || !(*it)["spec"].is_string())
      throw InputError(where + ": expected {\"spec\": \"BACKEND[/MODIFIER]...\", \"description\": \"...\"}");
    for (auto f = it->begin(); f != it->end(); ++f)
      if (f.key() != "spec" && f.key() != "description")
        throw InputError(where + ": unknown field \"" + f.key() + "\" (expected spec, description)");
    Variant v;
    try {
      v = ParseVariant((*it)["spec"].get<std::string>());
    } catch (const InputError& e) {
      throw InputError(where + ": " + e.what());
    }
    v.name = it.key();
    if (it->contains("description")) {
      if (!(*it)["description"].is_string()) throw InputError(where + ": \"description\": expected a string");
      v.description = (*it)["description"].get<std::string>();
    }
    out[it.key()] = v;
  }
  return out;
}

std::string DefaultVariantFile() { return std::string(MOTIF_SERVICE_DIR) + "/batch/variants.json"; }

std::vector<Variant> ExpandVariants(const std::vector<std::string>& items, const std::map<std::string, Variant>& named) {
  std::vector<Variant> out;
  std::set<std::string> seen;
  auto add = [&](Variant v) {
    if (!seen.insert(v.name).second) throw InputError("--solvers: variant '" + v.name + "' is listed twice");
    out.push_back(std::move(v));
  };
  for (const std::string& item : items) {
    if (item == "all") {
      for (const std::string& b : opt::BackendNames())
        if (!seen.count(b)) add(ParseVariant(b));
      for (const auto& [name, v] : named)
        if (!seen.count(name)) add(v);
    } else if (named.count(item)) {
      add(named.at(item));
    } else {
      try {
        add(ParseVariant(item));
      } catch (const InputError& e) {
        std::string list;
        for (const auto& [name, v] : named) list += (list.empty() ? "" : ", ") + name;
        throw InputError(std::string("--solvers: ") + e.what() + (list.empty() ? "" : "; named variants: " + list));
      }
    }
  }
  if (out.empty()) throw InputError("--solvers: expected at least one variant (e.g. ipopt,slsqp or all)");
  return out;
}

MovementRequest ApplyVariant(const MovementRequest& request, const Variant& v, double time_limit) {
  MovementRequest r = request;
  UseBackend(r, v.backend);
  if (v.gradient) r.gradient = *v.gradient;
  if (v.max_iterations) r.solver.max_iterations = *v.max_iterations;
  else if (opt::IsDerivativeFree(v.backend)) r.solver.max_iterations = std::max(r.solver.max_iterations, 400);
  for (const auto& [k, value] : v.options) r.solver.extra[k] = value;
  if (time_limit > 0) r.solver.time_limit = time_limit;
  return r;
}

Eigen::VectorXd PerturbedStart(const Eigen::VectorXd& initial, const Eigen::VectorXd& lower,
                               const Eigen::VectorXd& upper, double spread, long long seed, int k) {
  std::mt19937 rng(static_cast<std::uint32_t>(static_cast<unsigned long long>(seed) * 1000003ull +
                                              static_cast<unsigned long long>(k)));
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd x = initial;
  for (int i = 0; i < x.size(); ++i) {
    const double half = 0.5 * (upper[i] - lower[i]);
    x[i] = std::clamp(initial[i] + spread * u(rng) * half, lower[i], upper[i]);
  }
  return x;
}

}  // namespace motif::batch
