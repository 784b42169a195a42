#pragma once
// Shared by the viewer tests: running commands, the fixture's solved result, the page data.
#include "model/kinematics.h"
#include "service/movement_request.h"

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

// A record in that format made from the solve result's rollout: "measured" joints = the
// rollout's, object poses by forward kinematics with the cup in the hand.
inline nlohmann::json RecordFromResult(const nlohmann::json& result) {
  using json = nlohmann::json;
  auto session = BuildSession(LoadRequest(ShippedRequest("stack_obstacle")));
  const Model& model = *session->model;
  Data data(model);
  const std::vector<std::string> objects{"table", "cup_red", "cup_blue", "ball_green", "obstacle"};
  json frames = json::array();
  const json& traj = result["trajectory"];
  const std::size_t n = traj["t"].size();
  for (std::size_t i = 0; i < n; ++i) {
    const std::vector<double> q = traj["q"][i];
    ForwardKinematics(model, data, Eigen::Map<const Eigen::VectorXd>(q.data(), q.size()));
    json poses = json::array();
    for (const std::string& o : objects) {
      const Eigen::Isometry3d& X = data.X_WB[model.BodyIndex(o)];
      const Eigen::Quaterniond r(X.linear());
      poses.push_back({X.translation().x(), X.translation().y(), X.translation().z(), r.w(), r.x(), r.y(), r.z()});
    }
    frames.push_back({{"t", traj["t"][i]}, {"phase", i < n / 2 ? "move" : "hold"}, {"q", q}, {"q_cmd", q},
                      {"objects", poses}, {"clearance", result["clearance_trajectory"]["optimised"][i]}, {"placement", 0.01}});
  }
  const double t_end = traj["t"].back();
  return json{{"format", "motif-execution-record"},
              {"version", 1},
              {"name", "stack_obstacle"},
              {"joints", traj["joints"]},
              {"objects", objects},
              {"control_dt", 0.01},
              {"physics_dt", 0.001},
              {"frames", frames},
              {"events", {{{"t", 0.0}, {"type", "grasp"}, {"object", "cup_red"}, {"hand", "left_grasp"}}}},
              {"phases", {{{"name", "move"}, {"start", 0.0}, {"end", t_end / 2}}, {{"name", "hold"}, {"start", t_end / 2}, {"end", t_end}}}},
              {"outcome", {{"status", "success"}, {"placement_error_m", 0.004}, {"tilt_deg", 1.5}, {"min_clearance_m", 0.031}}}};
}

// The execution record of that result (motif execute --record), made once by the first test
// that needs it (written aside and renamed, so parallel tests never read half a file). The
// path does not exist if motif execute could not make it.
inline std::string StackObstacleRecord() {
  const std::string path = MOTIF_VIEWER_RECORD;
  if (!fs::exists(path)) {
    const std::string aside = path + "." + std::to_string(getpid());
    Motif("execute " + ShippedRequest("stack_obstacle") + " --result " + Quote(StackObstacleResult()) + " --record " +
          Quote(aside));
    if (fs::exists(aside)) fs::rename(aside, path);
  }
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
