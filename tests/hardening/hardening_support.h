#pragma once
// Shared by the hardening regression tests (issue 9): run the real `motif` executable on
// files written into a fresh temporary directory, with a time bound, and look at the exit
// status and the message.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace motif::hardening {

namespace fs = std::filesystem;

struct RunResult {
  int status = -1;      ///< exit status; 124: killed by the time bound; -1: by a signal
  std::string output;   ///< stdout and stderr
  double seconds = 0.0;
};

/// Runs `motif <args>` under `timeout <limit_s>`.
inline RunResult Motif(const std::string& args, int limit_s = 60) {
  RunResult r;
  const std::string command =
      "timeout -s KILL " + std::to_string(limit_s) + " " + std::string(MOTIF_EXE) + " " + args + " 2>&1";
  const auto t0 = std::chrono::steady_clock::now();
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buf;
  while (std::fgets(buf.data(), buf.size(), pipe))
    if (r.output.size() < (1u << 20)) r.output += buf.data();
  const int raw = pclose(pipe);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  if (r.status == 137) r.status = 124;  // timeout -s KILL
  return r;
}

inline std::string Read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// A fresh directory per test, removed afterwards.
class HardeningTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("motif_hardening_" + std::to_string(getpid()) + "_" + info->test_suite_name() + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  std::string Write(const std::string& name, const std::string& text) const {
    std::ofstream(Path(name), std::ios::binary) << text;
    return Path(name);
  }
  static std::string Source(const std::string& rel) { return std::string(MOTIF_SOURCE_DIR) + "/" + rel; }
  fs::path dir_;
};

/// Exit status 2 and every `parts` in the message.
#define MOTIF_EXPECT_INPUT_ERROR(run, ...)                                                                   \
  do {                                                                                                     \
    const ::motif::hardening::RunResult& r_ = (run);                                                       \
    EXPECT_EQ(r_.status, 2) << r_.output;                                                                  \
    EXPECT_EQ(r_.output.find("internal error"), std::string::npos) << r_.output;                           \
    for (const char* part_ : {__VA_ARGS__})                                                                \
      EXPECT_NE(r_.output.find(part_), std::string::npos) << "'" << part_ << "' not in: " << r_.output;    \
  } while (0)

}  // namespace motif::hardening
