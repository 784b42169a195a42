#include "service/batch/remote.h"

#include "model/error.h"
#include "service/dds/client.h"

#include <chrono>
#include <deque>

namespace motif::batch {
namespace {
using nlohmann::json;
using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point since) { return std::chrono::duration<double>(Clock::now() - since).count(); }
}  // namespace

std::vector<json> RunRemote(const std::vector<RemoteRun>& runs, int domain, int jobs, double wait_s,
                            const PoolOptions& o) {
  dds::ClientOptions co;
  co.domain = domain;
  dds::Client client(co);
  if (client.WaitForServers(1, wait_s) < 1)
    throw InputError("--via-dds: no motif serve found on DDS domain " + std::to_string(domain) + " within " +
                     std::to_string(static_cast<int>(wait_s)) + " s (start one: motif serve --domain " +
                     std::to_string(domain) + ")");
  struct Flight {
    std::size_t run;
    std::string id;
    Clock::time_point start;
  };
  std::vector<json> records(runs.size());
  std::deque<Flight> flying;
  std::size_t next = 0;
  auto last_tick = Clock::now();
  while (next < runs.size() || !flying.empty()) {
    while (next < runs.size() && static_cast<int>(flying.size()) < std::max(1, jobs)) {
      const auto t0 = Clock::now();
      flying.push_back({next, client.Submit(runs[next].request), t0});
      ++next;
    }
    for (auto it = flying.begin(); it != flying.end();) {
      const RemoteRun& run = runs[it->run];
      const std::optional<dds::Answer> answer = client.Wait(it->id, 0.02);
      json rec{{"request", run.request.name}, {"variant", run.variant}, {"repeat", run.repeat}};
      bool done = false;
      if (answer) {
        const json& res = answer->result;
        std::string check;
        try {
          auto session = BuildSession(run.request);
          check = CheckResult(*session, res);
        } catch (const InputError& e) {
          check = std::string("invalid input: ") + e.what();
        }
        if (res.contains("cost")) {
          FillRecord(rec, {{res, check}});
        } else {
          rec["status"] = res.value("status", "failed");
          rec["message"] = res.value("message", "");
          rec["success"] = false;
          rec["check"] = check;
        }
        rec["worker_time_s"] = Seconds(it->start);
        rec["server"] = answer->server_id;
        rec["server_time_s"] = answer->server_time_s;
        client.Forget(it->id);
        done = true;
      } else if (Seconds(it->start) > run.watchdog_s) {
        client.Cancel(it->id);
        client.Forget(it->id);
        rec = LostRecord(run.request.name, run.variant, run.repeat,
                         "no answer from the service within " + std::to_string(static_cast<int>(run.watchdog_s)) +
                             " s (cancelled)");
        done = true;
      }
      if (done) {
        records[it->run] = rec;
        if (o.on_done) o.on_done(it->run, rec);
        it = flying.erase(it);
      } else {
        ++it;
      }
    }
    if (o.on_tick && Seconds(last_tick) > 0.2) {
      o.on_tick();
      last_tick = Clock::now();
    }
  }
  return records;
}

}  // namespace motif::batch
