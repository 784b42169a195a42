// The DDS service with real processes on loopback: `motif serve` and `motif request` against
// `motif solve`, concurrency, cancel, deadlines, late readers, shutdown.
#include "tests/service/support.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <mutex>

namespace motif::test {
namespace {

void ExpectSameSolution(const nlohmann::json& a, const nlohmann::json& b, const std::string& what) {
  ASSERT_EQ(a.value("status", ""), b.value("status", "")) << what << ": " << a.value("message", "") << " / "
                                                          << b.value("message", "");
  ASSERT_TRUE(a.contains("viapoints") && b.contains("viapoints")) << what;
  const auto& va = a["viapoints"]["values"];
  const auto& vb = b["viapoints"]["values"];
  ASSERT_EQ(va.size(), vb.size()) << what;
  for (std::size_t k = 0; k < va.size(); ++k)
    for (std::size_t i = 0; i < va[k].size(); ++i)
      EXPECT_NEAR(va[k][i].get<double>(), vb[k][i].get<double>(), 1e-9) << what << " via-point " << k << "[" << i << "]";
  for (const char* c : {"cost", "initial_cost"})
    for (auto it = a[c].begin(); it != a[c].end(); ++it)
      EXPECT_NEAR(it->get<double>(), b[c].value(it.key(), std::nan("")), 1e-9 * std::max(1.0, std::abs(it->get<double>())))
          << what << " " << c << "." << it.key();
}

// For each shipped request: `motif request` through `motif serve` gives what `motif solve` gives.
TEST_F(ServiceTest, ShippedRequestsAsSolve) {
  StartServer("s1", 2);
  struct Run {
    std::string name, solved, served;
    pid_t solve, request;
  };
  std::vector<Run> runs;
  // All at once: the server's two workers and the in-process solves share the cores.
  for (const std::string& shipped : ShippedRequests()) {
    Run r;
    r.name = std::filesystem::path(shipped).stem().string();
    // The request's own settings, but a wall-clock time limit that a loaded machine does not
    // reach: otherwise the two solves may stop at different iterations.
    const std::string path = WriteRequest(r.name, {{"solver", {{"time_limit", 600}}}}, r.name);
    r.solved = (dir_ / (r.name + ".solve.json")).string();
    r.served = (dir_ / (r.name + ".serve.json")).string();
    r.solve = Start({MOTIF_EXE, "solve", path, "--json", "-o", r.solved}, "/dev/null");
    r.request = Start({MOTIF_EXE, "request", path, "--json", "--timeout", "300", "--domain", std::to_string(domain_), "-o",
                       r.served},
                      "/dev/null");
    runs.push_back(r);
  }
  for (const Run& r : runs) {
    const int rs = Wait(r.solve, 400), rr = Wait(r.request, 400);
    EXPECT_EQ(rs, rr) << r.name;
    ASSERT_GE(rr, 0) << r.name;
    ASSERT_NE(rr, 3) << r.name << ": no server answered";
    ExpectSameSolution(ReadJson(r.solved), ReadJson(r.served), r.name);
  }
}

// 5 client processes x 10 requests against one 2-worker server: every answer is its own.
TEST_F(ServiceTest, FiveClientsTenRequestsEach) {
  StartServer("s1", 2, {"--max-queue", "64"});
  const nlohmann::json fast = FastStart();
  std::vector<pid_t> clients;
  for (int c = 0; c < 5; ++c) {
    std::string script;
    for (int i = 0; i < 10; ++i) {
      const std::string name = "c" + std::to_string(c) + "_r" + std::to_string(i);
      const int K = 1 + (c + i) % 4;
      nlohmann::json o = fast;
      o.merge_patch({{"name", name}, {"viapoints", K}, {"solver", {{"max_iterations", 2}}}});
      const std::string req = WriteRequest(name, o);
      // The client's own timeout scales as the test's limits do (support/time_scale.h).
      const int timeout = static_cast<int>(Scaled(120.0));
      script += std::string(MOTIF_EXE) + " request " + req + " --json --timeout " + std::to_string(timeout) +
                " --domain " + std::to_string(domain_) +
                " -o " + (dir_ / (name + ".out.json")).string() + " > /dev/null || echo fail " + name + "\n";
    }
    clients.push_back(Start({"/bin/sh", "-c", script}, (dir_ / ("client" + std::to_string(c) + ".txt")).string()));
  }
  for (pid_t p : clients) EXPECT_EQ(Wait(p, 300), 0);
  int answered = 0;
  for (int c = 0; c < 5; ++c)
    for (int i = 0; i < 10; ++i) {
      const std::string name = "c" + std::to_string(c) + "_r" + std::to_string(i);
      const std::string out = (dir_ / (name + ".out.json")).string();
      ASSERT_TRUE(std::filesystem::exists(out)) << name << " not answered";
      const nlohmann::json r = ReadJson(out);
      EXPECT_EQ(r.value("name", ""), name);
      ASSERT_TRUE(r.contains("viapoints")) << name << ": " << r.dump().substr(0, 300);
      EXPECT_EQ(static_cast<int>(r["viapoints"]["values"].size()), 1 + (c + i) % 4) << name;
      EXPECT_LE(r["stats"]["iterations"].get<int>(), 2) << name;
      ++answered;
    }
  EXPECT_EQ(answered, 50);
}

// No server on the domain: exit 3 within the timeout (plus start-up).
TEST_F(ServiceTest, NoServerExitsThree) {
  const std::string req = WriteRequest("lonely", {});
  const Clock::time_point t0 = Clock::now();
  const std::string err = (dir_ / "err.txt").string();
  const pid_t p = Start({MOTIF_EXE, "request", req, "--timeout", "1", "--domain", std::to_string(domain_)}, "/dev/null", err);
  EXPECT_EQ(Wait(p, 20), 3);
  const double t = Since(t0);
  std::printf("no server: exit 3 after %.3f s (timeout 1 s)\n", t);
  EXPECT_LT(t, 3.0);
  std::ifstream in(err);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("no server answered within 1 s"), std::string::npos) << text;
}

// Cancel ends a long solve within 100 ms with status cancelled.
TEST_F(ServiceTest, CancelWithin100ms) {
  StartServer("s1", 1);
  dds::Client client(ClientOn(domain_));
  ASSERT_EQ(client.WaitForServers(1, 20), 1);
  std::atomic<int> progress{0};
  std::mutex m;
  std::vector<double> elapsed;  // of each progress message
  const std::string id = client.Submit(LongRequest(), Progress([&](const dds::ProgressInfo& p) {
                                                         std::lock_guard<std::mutex> lock(m);
                                                         elapsed.push_back(p.elapsed);
                                                         if (p.iteration >= 1) ++progress;
                                                       }));
  const Clock::time_point t0 = Clock::now();
  while (progress < 2 && Since(t0) < 30) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  while (progress < 8 && Since(t0) < 30) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_GE(progress.load(), 2) << "no progress from the long solve";
  const Clock::time_point tc = Clock::now();
  client.Cancel(id);
  const auto a = client.Wait(id, 5);
  const double t = Since(tc);
  // Progress at most 10 Hz: consecutive messages at least ~0.1 s apart on the server's clock.
  std::lock_guard<std::mutex> lock(m);
  for (std::size_t k = 1; k + 1 < elapsed.size(); ++k)
    EXPECT_GE(elapsed[k] - elapsed[k - 1], 0.095) << "progress " << k;
  ASSERT_TRUE(a.has_value());
  EXPECT_EQ(a->result.value("status", ""), "cancelled");
  std::printf("cancel: answered after %.1f ms (%d progress messages before)\n", t * 1e3, progress.load());
  // 100 ms is the target; relaxed to 300 ms on a machine loaded beyond twice its cores.
  EXPECT_LT(t, Overloaded() ? 0.3 : 0.1);
  // The server keeps serving: a small request right after.
  const std::string id2 = client.Submit(SmallRequest());
  const auto b = client.Wait(id2, 60);
  ASSERT_TRUE(b.has_value());
  EXPECT_TRUE(b->result.contains("viapoints")) << b->result.dump().substr(0, 300);
}

// A 0.2 s deadline on a longer solve: status time limit within 50 ms of the deadline, with
// the best via-points so far. Three tries; the median counts (the machine is shared).
TEST_F(ServiceTest, DeadlineWithin50ms) {
  StartServer("s1", 1);
  dds::Client client(ClientOn(domain_));
  ASSERT_EQ(client.WaitForServers(1, 20), 1);
  // Warm the worker (page cache, first URDF load) so the deadline measures the solve.
  ASSERT_TRUE(client.Wait(client.Submit(SmallRequest(1)), 60).has_value());
  std::vector<double> times;
  int with_viapoints = 0;
  // The deadline scales like a solve in a sanitized build (kSolveScale): there a 0.2 s deadline
  // passed before the first iteration.
  const double deadline = 0.2 * kSolveScale;
  for (int k = 0; k < 3; ++k) {
    const Clock::time_point t0 = Clock::now();
    const std::string id = client.Submit(LongRequest(), WithDeadline(deadline));
    const auto a = client.Wait(id, 10);
    const double t = Since(t0);
    ASSERT_TRUE(a.has_value());
    std::printf("deadline %.1f s: answered after %.1f ms, status %s (%s), %d iterations in %.1f ms, on the server %.1f ms\n",
                deadline, t * 1e3, a->result.value("status", "").c_str(), a->result.value("message", "").c_str(),
                a->result.contains("stats") ? a->result["stats"].value("iterations", 0) : 0,
                a->result.contains("stats") ? a->result["stats"].value("wall_time_s", 0.0) * 1e3 : 0.0,
                a->server_time_s * 1e3);
    EXPECT_EQ(a->result.value("status", ""), "time limit") << a->result.value("message", "");
    with_viapoints += a->result.contains("viapoints") ? 1 : 0;
    times.push_back(t);
  }
  std::sort(times.begin(), times.end());
  // 50 ms is the target. On a machine loaded beyond twice its cores (shared builds, ctest -j)
  // every process gets a fraction of a core and one solver iteration alone can take 100 ms:
  // there only the status and an answer no later than the deadline (plus 0.8 s) are required,
  // and the figures are printed. So in a sanitized build: the server's margins before the
  // deadline are a few cost evaluations, measured when the request arrives, and a sanitized
  // evaluation beside ctest -j took up to a second (a 6 s deadline answered after 2.8 s, no
  // iteration done), so the timing says more about the sanitizers than about the server.
  const bool timed = !Overloaded() && kTimeScale == 1;
  std::printf("deadline: median %.1f ms%s\n", times[1] * 1e3,
              timed ? "" : " (machine overloaded or sanitized build: timing not asserted)");
  if (timed) {
    EXPECT_LT(std::abs(times[1] - deadline), 0.05) << "median answer time " << times[1] << " s";
    EXPECT_GE(with_viapoints, 2) << "the best via-points so far were missing";
  } else {
    EXPECT_LT(times[1], deadline + Scaled(0.8));
  }
}

// A client that starts after its result was published (same request id) still gets it, and
// the server does not solve it again.
TEST_F(ServiceTest, LateClientGetsItsResult) {
  StartServer("s1", 1, {"-v"});
  const std::string req = WriteRequest("late", {{"solver", {{"max_iterations", 2}}}});
  const std::string first = (dir_ / "first.json").string(), second = (dir_ / "second.json").string();
  const std::string dom = std::to_string(domain_);
  const int r1 =
      Wait(Start({MOTIF_EXE, "request", req, "--id", "late/1", "--domain", dom, "--timeout", "60", "-o", first}, "/dev/null"), 90);
  ASSERT_TRUE(r1 == 0 || r1 == 1) << r1;
  const Clock::time_point t0 = Clock::now();
  const int rc = Wait(Start({MOTIF_EXE, "request", req, "--id", "late/1", "--domain", dom, "--timeout", "20", "-o", second},
                            "/dev/null"),
                      30);
  std::printf("late client: answered in %.3f s (process start included)\n", Since(t0));
  EXPECT_LE(rc, 1);
  const nlohmann::json a = ReadJson(first), b = ReadJson(second);
  EXPECT_EQ(a.dump(), b.dump());
  std::ifstream log(dir_ / "s1.log");
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  std::size_t solved = 0;
  for (std::size_t p = text.find("late/1:"); p != std::string::npos; p = text.find("late/1:", p + 1)) ++solved;
  EXPECT_EQ(solved, 1u) << "solved more than once:\n" << text;
}

// SIGTERM: the request in flight is answered, the server exits 0.
TEST_F(ServiceTest, SigtermAnswersAndExitsZero) {
  const pid_t server = StartServer("s1", 1);
  dds::Client client(ClientOn(domain_));
  ASSERT_EQ(client.WaitForServers(1, 20), 1);
  std::atomic<int> progress{0};
  const std::string id = client.Submit(LongRequest(), Progress([&](const dds::ProgressInfo&) { ++progress; }));
  const Clock::time_point t0 = Clock::now();
  while (progress < 1 && Since(t0) < 30) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  kill(server, SIGTERM);
  const auto a = client.Wait(id, 10);
  ASSERT_TRUE(a.has_value());
  EXPECT_EQ(a->result.value("status", ""), "cancelled");
  EXPECT_EQ(Wait(server, 10), 0);
}

}  // namespace
}  // namespace motif::test
