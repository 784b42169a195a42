#pragma once
// Shared by the viewer tests: running commands, the fixture's solved result, the page data.
#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace motif::viewer::testing {

namespace fs = std::filesystem;

struct RunResult {
  int status = -1;
  std::string output;  // stdout and stderr
};

inline RunResult RunCommand(const std::string& command) {
  RunResult r;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buf;
  while (std::fgets(buf.data(), buf.size(), pipe)) r.output += buf.data();
  const int raw = pclose(pipe);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return r;
}

inline RunResult Motif(const std::string& args) { return RunCommand(std::string(MOTIF_EXE) + " " + args); }

inline std::string Read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void Write(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

inline std::string Quote(const std::string& s) { return "'" + s + "'"; }

inline std::string ShippedRequest(const std::string& name) {
  return std::string(MOTIF_SOURCE_DIR) + "/service/requests/" + name + ".json";
}

// The stack_obstacle result the ctest fixture (viewer.solve) writes; solved here when the
// test runs on its own.
inline std::string StackObstacleResult() {
  const std::string path = MOTIF_VIEWER_RESULT;
  if (!fs::exists(path)) Motif("solve " + ShippedRequest("stack_obstacle") + " -o " + Quote(path));
  return path;
}

// The page data: the JSON script element of a page.
inline nlohmann::json PageData(const std::string& page) {
  const std::string open = "<script type=\"application/json\" id=\"motif-data\">";
  const auto a = page.find(open);
  if (a == std::string::npos) return nullptr;
  const auto b = page.find("</script>", a);
  return nlohmann::json::parse(page.substr(a + open.size(), b - a - open.size()), nullptr, false);
}

// A temporary folder removed at the end of the test.
class TempDir {
 public:
  explicit TempDir(const std::string& tag)
      : path_(fs::temp_directory_path() / ("motif_viewer_" + tag + "_" + std::to_string(getpid()))) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    if (!std::getenv("MOTIF_KEEP_TEST_FILES")) fs::remove_all(path_);
  }
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

}  // namespace motif::viewer::testing
