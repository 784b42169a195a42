#pragma once
// Shared by the fuzz targets (tests/fuzz/*_fuzz.cc): the contract every parser must keep.
//
// Any input either parses or raises motif::InputError. Every other outcome is a bug the
// fuzzer reports: a crash or sanitizer finding, an uncaught std::exception (what motif's
// command line would answer with "internal error", exit 3), a hang (-timeout) or a memory
// blow-up (-rss_limit_mb).
#include "model/error.h"

#include <cstddef>
#include <cstdint>
#include <string>

namespace motif::fuzz {

inline std::string Text(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

// Runs `fn`; an InputError is a correct answer. Returns true if `fn` completed.
template <class Fn>
bool Accepts(Fn&& fn) {
  try {
    fn();
    return true;
  } catch (const motif::InputError&) {
    return false;
  }
}

}  // namespace motif::fuzz
