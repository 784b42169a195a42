#include "service/cli/util.h"

#include "model/error.h"

#include <charconv>
#include <cmath>
#include <cstdio>

namespace motif::cli {
namespace {
std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}
}  // namespace

std::vector<std::string> SplitList(const std::string& text) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= text.size()) {
    const auto comma = text.find(',', start);
    const std::string item = Trim(text.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (!item.empty()) out.push_back(item);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

std::vector<std::pair<std::string, double>> ParseAssignments(const std::string& text, const std::string& option) {
  std::vector<std::pair<std::string, double>> out;
  for (const std::string& item : SplitList(text)) {
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0)
      throw InputError(option + ": expected name=value, got '" + item + "'");
    const std::string name = Trim(item.substr(0, eq));
    const std::string value = Trim(item.substr(eq + 1));
    double v = 0.0;
    const auto res = std::from_chars(value.data(), value.data() + value.size(), v);
    if (res.ec != std::errc() || res.ptr != value.data() + value.size() || !std::isfinite(v))
      throw InputError(option + ": value of '" + name + "' must be a finite number, got '" + value + "'");
    out.emplace_back(name, v);
  }
  return out;
}

std::string FormatNumber(double value) {
  if (!std::isfinite(value)) return "null";
  if (value == 0.0) return "0";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", value);
  return buf;
}

}  // namespace motif::cli
