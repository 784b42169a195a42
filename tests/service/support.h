#pragma once
// Shared helpers of the service tests: real `motif` processes on loopback DDS, each test
// process on its own domain id, everything it starts killed at the end.
#include "service/dds/client.h"
#include "service/regression.h"
#include "support/dds_isolation.h"
#include "support/time_scale.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <csignal>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <spawn.h>
#include <string>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

extern char** environ;

namespace motif::test {

using Clock = std::chrono::steady_clock;
inline double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

inline std::string LoopbackConfig() { return std::string(MOTIF_SOURCE_DIR) + "/service/dds/cyclonedds-loopback.xml"; }

// A small request: the first shipped one with `iterations` Ipopt iterations.
inline MovementRequest SmallRequest(int iterations = 3) {
  MovementRequest r = LoadRequest(std::string(MOTIF_SOURCE_DIR) + "/service/requests/stack_left.json");
  r.solver.max_iterations = iterations;
  return r;
}

// A request that does not converge for a long time (about 370 iterations): no acceptable-level
// stop, tight tolerance, and Ipopt's limited-memory Hessian (with the Gauss-Newton Hessian
// the same request ends after about 22 iterations).
inline MovementRequest LongRequest() {
  MovementRequest r = LoadRequest(std::string(MOTIF_SOURCE_DIR) + "/service/requests/stack_left.json");
  r.solver.max_iterations = 100000;
  r.solver.tolerance = 1e-14;
  r.solver.time_limit = 60;
  r.solver.extra = {{"acceptable_iter", "0"}, {"hessian_approximation", "limited-memory"}};
  return r;
}

// True when the 1-minute load average exceeds twice the number of cores.
inline bool Overloaded() {
  double load = 0;
  if (std::FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf", &load) != 1) load = 0;
    std::fclose(f);
  }
  return load > 2.0 * static_cast<double>(std::thread::hardware_concurrency());
}

inline dds::ClientOptions ClientOn(int domain) {
  dds::ClientOptions o;
  o.domain = domain;
  return o;
}
inline dds::RequestHeader Header(const std::string& id) {
  dds::RequestHeader h;
  h.request_id = id;
  h.client_id = "test";
  return h;
}
inline dds::SubmitOptions Progress(std::function<void(const dds::ProgressInfo&)> f) {
  dds::SubmitOptions o;
  o.on_progress = std::move(f);
  return o;
}
inline dds::SubmitOptions WithDeadline(double s) {
  dds::SubmitOptions o;
  o.deadline = s;
  return o;
}

// Overrides that make stack_left cheap: the start of its preparatory reach given as q0 (no
// reach to roll out) and a 0.5 s movement.
inline nlohmann::json FastStart() {
  auto s = BuildSession(SmallRequest());
  nlohmann::json q0 = nlohmann::json::object();
  for (int i = 0; i < s->model->nq(); ++i) q0[s->model->coordinate(i).name] = s->q_start[i];
  return {{"q0", q0}, {"duration", 0.5}};
}

class ServiceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    test::IsolateDds(LoopbackConfig());  // support/dds_isolation.h
    domain_ = 20 + static_cast<int>(getpid() % 200);
    dir_ = std::filesystem::temp_directory_path() / ("motif_service_test_" + std::to_string(getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override {
    for (pid_t p : started_) {
      kill(p, SIGKILL);
      int st;
      waitpid(p, &st, 0);
    }
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }

  // Starts a process; stdout (and stderr) to files when given.
  pid_t Start(const std::vector<std::string>& args, const std::string& out = "", const std::string& err = "") {
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    if (!out.empty()) posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (!err.empty()) posix_spawn_file_actions_addopen(&fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    pid_t pid = -1;
    const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    EXPECT_EQ(rc, 0) << "posix_spawn " << args[0];
    started_.push_back(pid);
    return pid;
  }

  pid_t StartServer(const std::string& id, int workers = 2, std::vector<std::string> extra = {}) {
    std::vector<std::string> args{MOTIF_EXE, "serve", "--domain", std::to_string(domain_), "--id", id, "--workers",
                                  std::to_string(workers)};
    args.insert(args.end(), extra.begin(), extra.end());
    return Start(args, "", (dir_ / (id + ".log")).string());
  }

  // Exit status, or -1 when it did not end within `timeout` s (scaled: support/time_scale.h;
  // then it is killed), or 128 + signal.
  int Wait(pid_t pid, double timeout) {
    timeout = Scaled(timeout);
    const Clock::time_point t0 = Clock::now();
    int st = 0;
    while (true) {
      const pid_t r = waitpid(pid, &st, WNOHANG);
      if (r == pid) break;
      if (Since(t0) > timeout) {
        kill(pid, SIGKILL);
        waitpid(pid, &st, 0);
        Forget(pid);
        return -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    Forget(pid);
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  }

  void Forget(pid_t pid) { std::erase(started_, pid); }

  // Writes `r` as a request file with absolute scene and primitive (the request's own files).
  std::string WriteRequest(const std::string& name, const nlohmann::json& overrides, const std::string& base = "stack_left") {
    const std::string src = std::string(MOTIF_SOURCE_DIR) + "/service/requests/" + base + ".json";
    std::ifstream in(src);
    nlohmann::json j = nlohmann::json::parse(in);
    const auto dir = std::filesystem::path(src).parent_path();
    for (const char* k : {"scene", "primitive", "robot"})
      if (j.contains(k) && j[k].is_string()) j[k] = (dir / j[k].get<std::string>()).lexically_normal().string();
    if (overrides.is_object()) j.merge_patch(overrides);
    const std::string path = (dir_ / (name + ".json")).string();
    std::ofstream(path) << j.dump(1);
    return path;
  }

  static nlohmann::json ReadJson(const std::string& path) {
    std::ifstream in(path);
    return nlohmann::json::parse(in);
  }

  int domain_ = 0;
  std::filesystem::path dir_;
  std::vector<pid_t> started_;
};

}  // namespace motif::test
