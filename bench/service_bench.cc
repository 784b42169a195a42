// The DDS service (issue 12): request → result overhead beyond the solve, and throughput.
//
//   Service/InProcess/tiny     BuildSession + SolveRequest of a trivially small request here
//   Service/Request/tiny       the same request through `motif serve` (1 worker) on loopback
//   Service/Throughput/...     4 stack_left requests at once through 1 server x 1 worker,
//                              1 x 2 workers, 2 servers x 1 worker: requests per second
//
// Servers are `motif serve` processes started beside this binary on a private domain with the
// loopback configuration (service/dds/cyclonedds-loopback.xml) unless CYCLONEDDS_URI is set.
#include "service/dds/client.h"
#include "service/dds/worker.h"

#include <benchmark/benchmark.h>

#include <chrono>
#include <climits>
#include <csignal>
#include <filesystem>
#include <memory>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

extern char** environ;

namespace motif {
namespace {

std::string SourceDir() { return MOTIF_SOURCE_DIR_BENCH; }

std::string MotifExe() {
  char buf[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  buf[n > 0 ? n : 0] = 0;
  return (std::filesystem::path(buf).parent_path() / "motif").string();
}

int BenchDomain() { return 150 + static_cast<int>(getpid() % 70); }

void UseLoopback() {
  if (!getenv("CYCLONEDDS_URI"))
    setenv("CYCLONEDDS_URI", ("file://" + SourceDir() + "/service/dds/cyclonedds-loopback.xml").c_str(), 1);
}

// `motif serve` processes for the length of one benchmark.
class Servers {
 public:
  Servers(int count, int workers, int domain) {
    for (int i = 0; i < count; ++i) {
      const std::vector<std::string> args{MotifExe(), "serve", "--domain", std::to_string(domain), "--id",
                                          "bench" + std::to_string(i), "--workers", std::to_string(workers)};
      std::vector<char*> argv;
      for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      pid_t pid;
      if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) == 0) pids_.push_back(pid);
    }
  }
  ~Servers() {
    for (pid_t p : pids_) kill(p, SIGTERM);
    for (pid_t p : pids_) {
      int st;
      waitpid(p, &st, 0);
    }
  }

 private:
  std::vector<pid_t> pids_;
};

dds::ClientOptions ClientOn(int domain) {
  dds::ClientOptions o;
  o.domain = domain;
  return o;
}

MovementRequest Tiny() {
  MovementRequest r = LoadRequest(SourceDir() + "/service/requests/stack_left.json");
  r.viapoints = 1;
  r.duration = 0.1;
  r.solver.max_iterations = 1;
  // A given start instead of the 2.5 s preparatory reach: the solve itself is a few rollouts.
  auto s = BuildSession(r);
  r.have_q0 = true;
  for (int i = 0; i < s->model->nq(); ++i) r.q0[s->model->coordinate(i).name] = s->q_start[i];
  return r;
}

void BM_ServiceInProcess(benchmark::State& state) {
  const MovementRequest r = Tiny();
  for (auto _ : state) {
    auto s = BuildSession(r);
    benchmark::DoNotOptimize(SolveRequest(*s));
  }
}
BENCHMARK(BM_ServiceInProcess)->Name("Service/InProcess/tiny")->Unit(benchmark::kMillisecond)->UseRealTime();

// The CPU work the service adds around a solve, in one process: the client's RequestToIdl,
// the server's validation (ValidateIdl), the worker pipe's frames (CBOR) both ways and the
// worker's Materialise, and the result's JSON → IDL → JSON.
void BM_ServiceConversions(benchmark::State& state) {
  const MovementRequest r = Tiny();
  auto session = BuildSession(r);
  const nlohmann::json result = SolveRequest(*session);
  dds::Catalogue cat;
  cat.AddRobot("humanoid", movement::DefaultRobotDescriptionPath());
  dds::RequestHeader h;
  h.request_id = "bench/1";
  for (auto _ : state) {
    dds::Sample<motif_MovementRequest> s(&motif_MovementRequest_desc);
    dds::RequestToIdl(r, h, s.get());
    dds::PortableRequest pr;
    dds::ValidateIdl(*s, cat, &pr);
    std::string pipe = dds::EncodeFrame(nlohmann::json{{"request", pr.request}, {"poses", pr.poses}});
    nlohmann::json job, back;
    dds::TakeFrame(pipe, job);
    benchmark::DoNotOptimize(dds::Materialise({job["request"], job["poses"]}, "bench"));
    pipe = dds::EncodeFrame(nlohmann::json{{"result", result}});
    dds::TakeFrame(pipe, back);
    dds::Sample<motif_MovementResult> rs(&motif_MovementResult_desc);
    dds::ResultToIdl(back["result"], "bench/1", "c", "s", 0.0, rs.get());
    benchmark::DoNotOptimize(dds::ResultFromIdl(*rs));
  }
}
BENCHMARK(BM_ServiceConversions)->Name("Service/Conversions/tiny")->Unit(benchmark::kMillisecond);

void BM_ServiceRequest(benchmark::State& state) {
  UseLoopback();
  const int domain = BenchDomain();
  Servers servers(1, 1, domain);
  dds::Client client(ClientOn(domain));
  if (client.WaitForServers(1, 30) < 1) {
    state.SkipWithError("no server");
    return;
  }
  const MovementRequest r = Tiny();
  client.Wait(client.Submit(r), 30);  // warm the worker
  double server_time = 0;
  for (auto _ : state) {
    const std::string id = client.Submit(r);
    const auto a = client.Wait(id, 30);
    if (!a) {
      state.SkipWithError("no answer");
      break;
    }
    server_time += a->server_time_s;
    client.Forget(id);
  }
  state.counters["server_ms"] = benchmark::Counter(server_time * 1e3 / static_cast<double>(state.iterations()));
}
BENCHMARK(BM_ServiceRequest)->Name("Service/Request/tiny")->Unit(benchmark::kMillisecond)->UseRealTime();

// Throughput: 8 full stack_left requests submitted at once.
void BM_ServiceThroughput(benchmark::State& state) {
  UseLoopback();
  const int domain = BenchDomain() + 1;
  const int count = static_cast<int>(state.range(0)), workers = static_cast<int>(state.range(1));
  Servers servers(count, workers, domain);
  dds::Client client(ClientOn(domain));
  if (client.WaitForServers(count, 30) < count) {
    state.SkipWithError("servers did not start");
    return;
  }
  const MovementRequest r = LoadRequest(SourceDir() + "/service/requests/stack_left.json");
  constexpr int kRequests = 4;
  for (auto _ : state) {
    std::vector<std::string> ids;
    for (int i = 0; i < kRequests; ++i) ids.push_back(client.Submit(r));
    for (const std::string& id : ids) {
      if (!client.Wait(id, 300)) state.SkipWithError("no answer");
      client.Forget(id);
    }
  }
  state.counters["requests_per_s"] =
      benchmark::Counter(static_cast<double>(kRequests) * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ServiceThroughput)
    ->Name("Service/Throughput/servers_workers")
    ->Args({1, 1})
    ->Args({1, 2})
    ->Args({2, 1})
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

}  // namespace
}  // namespace motif
