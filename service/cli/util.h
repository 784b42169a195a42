#pragma once
/// Small parsing and formatting helpers shared by the sub-commands.
#include <string>
#include <utility>
#include <vector>

namespace motif::cli {

/// "a,b,,c" → {"a","b","c"} (whitespace trimmed, empty items dropped).
std::vector<std::string> SplitList(const std::string& text);
/// "name=value,..." → pairs; throws InputError naming `option` and the bad item.
std::vector<std::pair<std::string, double>> ParseAssignments(const std::string& text, const std::string& option);
/// Shortest round-trip decimal text of a double (%.17g), "0" for -0; NaN/inf as null.
std::string FormatNumber(double value);

}  // namespace motif::cli
