// Faults: 1000 malformed typed requests, a server killed (-9) mid-solve while another runs.
#include "tests/service/support.h"
#include "tests/support/sanitizers.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <random>

namespace motif::test {
namespace {

long RssKb(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  return -1;
}

void SetText(char*& s, const std::string& v) {
  dds_free(s);
  s = dds_string_dup(v.c_str());
}

template <class Seq>
void Resize(Seq& seq, uint32_t n) {
  using E = std::remove_pointer_t<decltype(seq._buffer)>;
  E* b = static_cast<E*>(dds_alloc(std::max<uint32_t>(n, 1) * sizeof(E)));
  std::memset(static_cast<void*>(b), 0, std::max<uint32_t>(n, 1) * sizeof(E));
  for (uint32_t i = 0; i < std::min(n, seq._length); ++i) b[i] = seq._buffer[i];
  if constexpr (std::is_same_v<E, double>) {
    for (uint32_t i = seq._length; i < n; ++i) b[i] = 0.5;
    dds_free(seq._buffer);
  } else {
    // Only used for numeric sequences here.
    static_assert(std::is_arithmetic_v<E>);
    dds_free(seq._buffer);
  }
  seq._buffer = b;
  seq._length = seq._maximum = n;
  seq._release = true;
}

// Breaks one thing in `s` (kind in [0, 12)); returns the kind's name.
const char* Break(motif_MovementRequest& s, int kind, std::mt19937& rng) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  std::vector<double*> numbers = {&s.dt, &s.margin, &s.clearance, &s.weights.imitation, &s.weights.collision,
                                  &s.weights.smoothness, &s.bound_position, &s.bound_angle, &s.solver.tolerance,
                                  &s.solver.time_limit, &s.deadline, &s.duration,
                                  &s.scene.objects._buffer[0].pose.position[2], &s.scene.objects._buffer[1].saliency,
                                  &s.primitive.mean._buffer[7], &s.primitive.time._buffer[3],
                                  &s.primitive.gmm_weights._buffer[0]};
  auto pick = [&](std::size_t n) { return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng); };
  switch (kind) {
    case 0: *numbers[pick(numbers.size())] = nan; return "NaN";
    case 1: *numbers[pick(numbers.size())] = (pick(2) ? inf : -inf); return "infinity";
    case 2:
      switch (pick(4)) {
        case 0: Resize(s.primitive.mean, s.primitive.mean._length - 1); break;
        case 1: Resize(s.primitive.covariance, s.primitive.covariance._length + 3); break;
        case 2: Resize(s.primitive.time, s.primitive.time._length - 2); break;
        default: Resize(s.primitive.gmm_means, s.primitive.gmm_means._length + 1); break;
      }
      return "wrong sequence length";
    case 3: SetText(s.robot, "r2d2"); return "unknown robot";
    case 4:
      s.have_q0 = true;
      s.q0._buffer = static_cast<motif_NamedValue*>(dds_alloc(sizeof(motif_NamedValue)));
      s.q0._buffer[0].name = dds_string_dup("no_such_joint");
      s.q0._buffer[0].value = 0.1;
      s.q0._length = s.q0._maximum = 1;
      s.q0._release = true;
      return "unknown joint";
    case 5: SetText(s.hand, "no_such_body"); return "unknown body";
    case 6: SetText(s.primitive_name, "no_such_primitive"); return "unknown primitive";
    case 7:
      if (pick(2))
        SetText(s.scene.objects._buffer[pick(s.scene.objects._length)].name, "");
      else
        SetText(s.primitive.l1, "");
      return "empty string";
    case 8:
      if (pick(2)) {
        Resize(s.primitive.time, 5000);
      } else {
        SetText(s.name, std::string(5000, 'x'));
      }
      return "oversized";
    case 9: s.dt = -0.01 * (1 + static_cast<double>(pick(10))); return "negative dt";
    case 10: s.viapoints = 0; return "via-points 0";
    default: s.viapoints = 1000000; return "via-points 1e6";
  }
}

TEST_F(ServiceTest, ThousandMalformedRequests) {
  const pid_t server = StartServer("s1", 2, {"--max-queue", "16"});
  dds::Client client(ClientOn(domain_));
  ASSERT_EQ(client.WaitForServers(1, 20), 1);
  const MovementRequest base = SmallRequest(3);
  // One valid request first, so the server's memory is measured after it has solved once.
  const auto first = client.Wait(client.Submit(base), 60);
  ASSERT_TRUE(first.has_value());
  const long rss0 = RssKb(server);

  std::mt19937 rng(12);
  std::vector<std::unique_ptr<dds::Sample<motif_MovementRequest>>> samples;
  std::vector<std::string> ids, kinds;
  for (int i = 0; i < 1000; ++i) {
    auto s = std::make_unique<dds::Sample<motif_MovementRequest>>(&motif_MovementRequest_desc);
    dds::RequestToIdl(base, Header("bad/" + std::to_string(i)), s->get());
    kinds.push_back(Break(*s->get(), i % 12, rng));
    ids.push_back(client.SubmitTyped(s->get()));
    samples.push_back(std::move(s));
  }
  std::map<std::string, int> statuses;
  std::map<std::string, int> per_kind;
  for (int i = 0; i < 1000; ++i) {
    const auto a = client.Wait(ids[i], 60);
    ASSERT_TRUE(a.has_value()) << ids[i] << " (" << kinds[i] << ") not answered";
    const std::string st = a->result.value("status", "");
    ++statuses[st];
    ++per_kind[kinds[i]];
    EXPECT_TRUE(st == "invalid input" || st == "rejected") << kinds[i] << ": " << st << " " << a->result.value("message", "");
    EXPECT_FALSE(a->result.value("message", "").empty()) << kinds[i];
    client.Forget(ids[i]);
  }
  const long rss1 = RssKb(server);
  std::printf("1000 malformed requests:");
  for (const auto& [st, n] : statuses) std::printf(" %d %s;", n, st.c_str());
  std::printf("\n  by kind:");
  for (const auto& [k, n] : per_kind) std::printf(" %s %d;", k.c_str(), n);
  std::printf("\n  server RSS %ld kB before, %ld kB after\n", rss0, rss1);
  // Under AddressSanitizer freed memory waits in its quarantine (256 MB by default) instead of
  // going back to the allocator, so RSS says nothing about a leak there; LeakSanitizer checks
  // the server at its exit instead (.ci/sanitize).
  if (!MOTIF_TEST_SANITIZED_ALLOCATOR) {
    EXPECT_LT(rss1 - rss0, 64 * 1024) << "server memory grew by more than 64 MB";
  }

  // The next valid request is answered correctly: as solved in this process.
  const auto ok = client.Wait(client.Submit(base), 60);
  ASSERT_TRUE(ok.has_value());
  auto session = BuildSession(base);
  const nlohmann::json expected = SolveRequest(*session);
  ASSERT_EQ(ok->result.value("status", ""), expected.value("status", ""));
  EXPECT_NEAR(ok->result["cost"]["total"].get<double>(), expected["cost"]["total"].get<double>(), 1e-9);
  const auto& va = ok->result["viapoints"]["values"];
  const auto& vb = expected["viapoints"]["values"];
  ASSERT_EQ(va.size(), vb.size());
  for (std::size_t k = 0; k < va.size(); ++k)
    for (std::size_t j = 0; j < va[k].size(); ++j) EXPECT_NEAR(va[k][j].get<double>(), vb[k][j].get<double>(), 1e-9);

  // Stopped as an operator stops it, the server exits 0 (in .ci/sanitize, LeakSanitizer's
  // check of everything the 1000 requests left behind runs at that exit and would change it).
  kill(server, SIGTERM);
  EXPECT_EQ(Wait(server, 60), 0) << "the server did not exit cleanly after SIGTERM (see its log)";
}

// kill -9 of the server solving a request while a second server runs: still answered.
TEST_F(ServiceTest, KilledServerMidSolveIsReplaced) {
  const pid_t a = StartServer("a1", 1);
  StartServer("b1", 1);
  dds::Client client(ClientOn(domain_));
  ASSERT_EQ(client.WaitForServers(2, 20), 2);
  MovementRequest r = LongRequest();
  r.solver.max_iterations = 15;  // a few seconds on the second server
  std::string solving;
  std::mutex m;
  const std::string id = client.Submit(r, Progress([&](const dds::ProgressInfo& p) {
                                             std::lock_guard<std::mutex> lock(m);
                                             solving = p.server_id;
                                           }));
  const Clock::time_point t0 = Clock::now();
  while (Since(t0) < 30) {
    {
      std::lock_guard<std::mutex> lock(m);
      if (!solving.empty()) break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  {
    std::lock_guard<std::mutex> lock(m);
    ASSERT_EQ(solving, "a1") << "the request went to '" << solving << "'";
  }
  kill(a, SIGKILL);
  const Clock::time_point tk = Clock::now();
  Wait(a, 5);
  const auto answer = client.Wait(id, 90);
  ASSERT_TRUE(answer.has_value()) << "not answered after the server was killed";
  std::printf("killed server a1 mid-solve: answered by %s %.2f s after the kill (status %s)\n",
              answer->server_id.c_str(), Since(tk), answer->result.value("status", "").c_str());
  EXPECT_EQ(answer->server_id, "b1");
  EXPECT_TRUE(answer->result.contains("viapoints"));
  EXPECT_EQ(answer->result.value("status", ""), "iteration limit");
}

// kill -9 of the worker process solving a request: the server runs it again on a new worker.
TEST_F(ServiceTest, KilledWorkerIsRunAgain) {
  const pid_t server = StartServer("s1", 1);
  dds::Client client(ClientOn(domain_));
  ASSERT_EQ(client.WaitForServers(1, 20), 1);
  MovementRequest r = LongRequest();
  r.solver.max_iterations = 10;
  std::atomic<int> progress{0};
  const std::string id = client.Submit(r, Progress([&](const dds::ProgressInfo&) { ++progress; }));
  const Clock::time_point t0 = Clock::now();
  while (progress < 1 && Since(t0) < 30) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_GE(progress.load(), 1);
  // The server's only child is its worker.
  std::ifstream children("/proc/" + std::to_string(server) + "/task/" + std::to_string(server) + "/children");
  pid_t worker = 0;
  children >> worker;
  ASSERT_GT(worker, 0);
  kill(worker, SIGKILL);
  const auto a = client.Wait(id, 60);
  ASSERT_TRUE(a.has_value());
  std::printf("killed worker %d mid-solve: answered %s after %.2f s\n", worker, a->result.value("status", "").c_str(),
              Since(t0));
  EXPECT_EQ(a->result.value("status", ""), "iteration limit") << a->result.value("message", "");
}

}  // namespace
}  // namespace motif::test
