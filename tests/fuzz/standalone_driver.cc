// Driver for the fuzz targets when libFuzzer is not available (a GCC build): runs every
// corpus input, then -runs=N mutated inputs from a seeded std::mt19937, through the same
// LLVMFuzzerTestOneInput. It understands the libFuzzer flags ctest passes (-runs, -seed,
// -max_len; others are ignored) and positional corpus directories or files, so one command
// line serves both drivers. Unlike libFuzzer it has no coverage feedback: the mutations are
// blind, which makes it a regression and smoke test rather than a search.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

using Bytes = std::string;

// Tokens that have found bugs in motif's parsers (or would, in parsers like them).
const char* const kTokens[] = {
    "1e999", "-1e999", "1e308", "1e300", "-1e300", "1e-320", "0", "-0", "-1", "nan", "NaN", "inf", "-inf",
    "null", "true", "\"\"", "[", "]", "{", "}", ",", ":", "\"x\"", "18446744073709551617", "9223372036854775808",
    "4294967396", "\xEF\xBB\xBF", "\n", "#", "abc", "1 1", "0 0 0", "<", ">", "/>", "=\"\"", "\"1e308\"",
};

bool ReadFile(const std::filesystem::path& p, Bytes& out) {
  std::ifstream in(p, std::ios::binary);
  if (!in) return false;
  out.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return true;
}

void Run(const Bytes& b) { LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(b.data()), b.size()); }

Bytes Mutate(const std::vector<Bytes>& corpus, std::mt19937& rng, std::size_t max_len) {
  auto pick = [&](std::size_t n) { return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng); };
  Bytes b = corpus.empty() ? Bytes() : corpus[pick(corpus.size())];
  const int edits = 1 + static_cast<int>(pick(4));
  for (int e = 0; e < edits; ++e) {
    const std::size_t pos = b.empty() ? 0 : pick(b.size() + 1);
    switch (pick(7)) {
      case 0:  // flip a bit
        if (!b.empty()) b[std::min(pos, b.size() - 1)] ^= static_cast<char>(1u << pick(8));
        break;
      case 1:  // insert a random byte
        b.insert(b.begin() + static_cast<std::ptrdiff_t>(pos), static_cast<char>(pick(256)));
        break;
      case 2:  // erase a range
        if (!b.empty()) b.erase(std::min(pos, b.size() - 1), 1 + pick(16));
        break;
      case 3:  // duplicate a range
        if (!b.empty()) {
          const std::size_t from = pick(b.size());
          b.insert(pos, b.substr(from, 1 + pick(64)));
        }
        break;
      case 4:  // a token
      case 5:
        b.insert(pos, kTokens[pick(std::size(kTokens))]);
        break;
      default:  // splice another input
        if (!corpus.empty()) {
          const Bytes& o = corpus[pick(corpus.size())];
          if (!o.empty()) b = b.substr(0, pos) + o.substr(pick(o.size()));
        }
        break;
    }
  }
  if (b.size() > max_len) b.resize(max_len);
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  long runs = -1;
  unsigned seed = 1;
  std::size_t max_len = 0;
  std::vector<Bytes> corpus;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("-runs=", 0) == 0) {
      runs = std::stol(a.substr(6));
    } else if (a.rfind("-seed=", 0) == 0) {
      seed = static_cast<unsigned>(std::stoul(a.substr(6)));
    } else if (a.rfind("-max_len=", 0) == 0) {
      max_len = std::stoul(a.substr(9));
    } else if (a.rfind("-", 0) == 0) {
      continue;  // other libFuzzer flags
    } else if (std::filesystem::is_directory(a)) {
      std::vector<std::filesystem::path> files;
      for (const auto& e : std::filesystem::directory_iterator(a))
        if (e.is_regular_file()) files.push_back(e.path());
      std::sort(files.begin(), files.end());  // reproducible order
      for (const auto& f : files) {
        Bytes b;
        if (ReadFile(f, b)) corpus.push_back(std::move(b));
      }
    } else {
      Bytes b;
      if (!ReadFile(a, b)) {
        std::fprintf(stderr, "standalone fuzz driver: cannot read '%s'\n", a.c_str());
        return 2;
      }
      corpus.push_back(std::move(b));
    }
  }
  if (max_len == 0) {
    max_len = 4096;
    for (const Bytes& b : corpus) max_len = std::max(max_len, b.size());
  }
  for (const Bytes& b : corpus) Run(b);
  const long mutations = runs < 0 ? 0 : std::max(0L, runs - static_cast<long>(corpus.size()));
  std::mt19937 rng(seed);
  for (long r = 0; r < mutations; ++r) Run(Mutate(corpus, rng, max_len));
  std::printf("standalone fuzz driver: %zu corpus inputs + %ld mutations (seed %u), no failures\n", corpus.size(),
              mutations, seed);
  return 0;
}
