#include "service/dds/client.h"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <thread>
#include <unistd.h>

namespace motif::dds {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

// A server is taken as gone when its liveliness is lost or, as a safety net, when no status
// arrived for this long (it announces about every 0.25 s).
constexpr double kStale = 3.0;
constexpr std::size_t kEarlyResults = 512;

std::atomic<int> client_counter{0};

std::string DefaultClientId() {
  char host[256] = {};
  gethostname(host, sizeof host - 1);
  return std::string(host) + ":" + std::to_string(getpid()) + ":" + std::to_string(client_counter++);
}

struct ServerInfo {
  bool alive = false;
  int workers = 1, queued = 0, busy = 0;
  int assigned = 0;  // requests this client sent it since its last status
  std::set<std::string> robots;  // the robots it serves (its status)
  Clock::time_point last_seen{};
};

struct Pending {
  std::unique_ptr<Sample<motif_MovementRequest>> owned;
  motif_MovementRequest* sample = nullptr;
  std::string server;
  std::function<void(const ProgressInfo&)> on_progress;
  std::optional<Answer> answer;
};

}  // namespace

struct Client::Impl {
  explicit Impl(ClientOptions o) : options(std::move(o)), domain(options.domain) {
    if (options.client_id.empty()) options.client_id = DefaultClientId();
    result_reader = domain.Reader(TopicKind::kResult);
    progress_reader = domain.Reader(TopicKind::kProgress);
    status_reader = domain.Reader(TopicKind::kStatus);
    request_writer = domain.Writer(TopicKind::kRequest);
    cancel_writer = domain.Writer(TopicKind::kCancel);
    waitset = Entity(Check(dds_create_waitset(domain.participant.get()), "dds_create_waitset"));
    guard = Entity(Check(dds_create_guardcondition(domain.participant.get()), "dds_create_guardcondition"));
    for (dds_entity_t r : {result_reader.get(), progress_reader.get(), status_reader.get()}) {
      conditions.emplace_back(Check(dds_create_readcondition(r, DDS_ANY_STATE), "dds_create_readcondition"));
      Check(dds_waitset_attach(waitset.get(), conditions.back().get(), 0), "dds_waitset_attach");
    }
    Check(dds_waitset_attach(waitset.get(), guard.get(), 0), "dds_waitset_attach");
    thread = std::thread([this] { Loop(); });
  }

  ~Impl() {
    stop = true;
    dds_set_guardcondition(guard.get(), true);
    thread.join();
  }

  void Poke() { dds_set_guardcondition(guard.get(), true); }

  void Loop() {
    while (!stop) {
      dds_waitset_wait(waitset.get(), nullptr, 0, DDS_MSECS(50));
      dds_set_guardcondition(guard.get(), false);
      std::vector<std::pair<std::function<void(const ProgressInfo&)>, ProgressInfo>> calls;
      {
        std::lock_guard<std::mutex> lock(mutex);
        TakeResults();
        TakeProgress(calls);
        TakeStatus();
        Route();
      }
      for (auto& [f, p] : calls) f(p);
    }
  }

  void TakeResults() {
    while (true) {
      Loan loan(result_reader.get(), 16);
      if (loan.size() == 0) return;
      for (int i = 0; i < loan.size(); ++i) {
        if (!loan.valid(i)) continue;
        const motif_MovementResult& r = loan.at<motif_MovementResult>(i);
        const std::string id = Str(r.request_id);
        auto it = pending.find(id);
        if (it != pending.end() && it->second.answer) continue;
        Answer a{ResultFromIdl(r), Str(r.server_id), r.stats.server_time_s};
        if (it != pending.end()) {
          it->second.answer = std::move(a);
          answered.notify_all();
        } else {
          // Possibly a result this client asks for later (transient-local history).
          if (!early.count(id)) early_order.push_back(id);
          early[id] = std::move(a);
          while (early_order.size() > kEarlyResults) {
            early.erase(early_order.front());
            early_order.pop_front();
          }
        }
      }
    }
  }

  void TakeProgress(std::vector<std::pair<std::function<void(const ProgressInfo&)>, ProgressInfo>>& calls) {
    while (true) {
      Loan loan(progress_reader.get(), 16);
      if (loan.size() == 0) return;
      for (int i = 0; i < loan.size(); ++i) {
        if (!loan.valid(i)) continue;
        const motif_Progress& p = loan.at<motif_Progress>(i);
        auto it = pending.find(Str(p.request_id));
        if (it == pending.end() || it->second.answer || !it->second.on_progress) continue;
        calls.emplace_back(it->second.on_progress,
                           ProgressInfo{Str(p.request_id), Str(p.server_id), p.iteration, p.cost, p.elapsed});
      }
    }
  }

  void TakeStatus() {
    const Clock::time_point now = Clock::now();
    while (true) {
      Loan loan(status_reader.get(), 16);
      if (loan.size() == 0) break;
      for (int i = 0; i < loan.size(); ++i) {
        const motif_ServerStatus& s = loan.at<motif_ServerStatus>(i);
        const std::string id = Str(s.server_id);
        if (id.empty()) continue;
        ServerInfo& info = servers[id];
        if (loan.info(i).instance_state != DDS_IST_ALIVE) {
          info.alive = false;
          continue;
        }
        if (!loan.valid(i)) continue;
        info.alive = true;
        info.workers = std::max(1, static_cast<int>(s.workers));
        info.queued = s.queued;
        info.busy = s.busy;
        info.assigned = 0;
        info.last_seen = now;
        info.robots.clear();
        for (uint32_t k = 0; k < s.robots._length; ++k) info.robots.insert(Str(s.robots._buffer[k]));
      }
    }
    for (auto& [id, info] : servers)
      if (info.alive && Seconds(info.last_seen, now) > kStale) info.alive = false;
  }

  // The least-loaded live server; for a request naming a robot, among those that serve it
  // (when none does, any: its answer says that it does not).
  std::string Best(const std::string& robot) {
    bool any_serves = false;
    for (const auto& [id, info] : servers) any_serves |= info.alive && info.robots.count(robot) > 0;
    const bool filter = !robot.empty() && any_serves;
    std::string best;
    double score = 0;
    for (const auto& [id, info] : servers) {
      if (!info.alive || (filter && !info.robots.count(robot))) continue;
      const double s = static_cast<double>(info.queued + info.busy + info.assigned) / info.workers;
      if (best.empty() || s < score) {
        best = id;
        score = s;
      }
    }
    return best;
  }

  void Route() {
    for (auto& [id, p] : pending) {
      if (p.answer || p.sample == nullptr) continue;
      if (!p.server.empty() && servers.count(p.server) && servers[p.server].alive) continue;
      const std::string best = Best(Str(p.sample->robot));
      if (best.empty()) continue;  // no live server yet: keep waiting
      p.server = best;
      ++servers[best].assigned;
      dds_free(p.sample->server_id);
      p.sample->server_id = dds_string_dup(best.c_str());
      const dds_return_t rc = dds_write(request_writer.get(), p.sample);
      if (rc < 0) p.server.clear();  // try again on the next round
    }
  }

  std::string Add(const std::string& id, Pending p) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      auto e = early.find(id);
      if (e != early.end()) p.answer = std::move(e->second);
      pending[id] = std::move(p);
    }
    Poke();
    return id;
  }

  std::string NewId() { return options.client_id + "/" + std::to_string(counter++); }

  ClientOptions options;
  Domain domain;
  Entity result_reader, progress_reader, status_reader, request_writer, cancel_writer, waitset, guard;
  std::vector<Entity> conditions;
  std::thread thread;
  std::atomic<bool> stop{false};
  std::mutex mutex;
  std::condition_variable answered;
  std::map<std::string, Pending> pending;
  std::map<std::string, ServerInfo> servers;
  std::map<std::string, Answer> early;
  std::deque<std::string> early_order;
  std::atomic<long long> counter{0};
};

Client::Client(ClientOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}
Client::~Client() = default;

const std::string& Client::client_id() const { return impl_->options.client_id; }

std::string Client::Submit(const MovementRequest& request, SubmitOptions o) {
  RequestHeader h;
  h.request_id = o.request_id.empty() ? impl_->NewId() : o.request_id;
  h.client_id = impl_->options.client_id;
  h.robot = o.robot.empty() ? RobotName(request.robot) : o.robot;
  h.scene_name = o.scene_name;
  h.primitive_name = o.primitive_name;
  h.deadline = o.deadline;
  Pending p;
  p.owned = std::make_unique<Sample<motif_MovementRequest>>(&motif_MovementRequest_desc);
  RequestToIdl(request, h, p.owned->get());
  p.sample = p.owned->get();
  p.on_progress = std::move(o.on_progress);
  return impl_->Add(h.request_id, std::move(p));
}

std::string Client::SubmitTyped(motif_MovementRequest* request, std::function<void(const ProgressInfo&)> on_progress) {
  if (Str(request->request_id).empty()) {
    dds_free(request->request_id);
    request->request_id = dds_string_dup(impl_->NewId().c_str());
  }
  dds_free(request->client_id);
  request->client_id = dds_string_dup(impl_->options.client_id.c_str());
  Pending p;
  p.sample = request;
  p.on_progress = std::move(on_progress);
  return impl_->Add(Str(request->request_id), std::move(p));
}

std::optional<Answer> Client::Wait(const std::string& id, double timeout_s) {
  std::unique_lock<std::mutex> lock(impl_->mutex);
  const auto until = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
  impl_->answered.wait_until(lock, until, [&] {
    auto it = impl_->pending.find(id);
    return it != impl_->pending.end() && it->second.answer.has_value();
  });
  auto it = impl_->pending.find(id);
  if (it == impl_->pending.end() || !it->second.answer) return std::nullopt;
  // Typed requests belong to the caller: no longer referenced once answered.
  it->second.sample = it->second.owned ? it->second.owned->get() : nullptr;
  return it->second.answer;
}

void Client::Cancel(const std::string& id) {
  motif_Cancel c{};
  std::string rid = id, cid = impl_->options.client_id;
  c.request_id = rid.data();
  c.client_id = cid.data();
  dds_write(impl_->cancel_writer.get(), &c);
}

void Client::Forget(const std::string& id) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->pending.erase(id);
}

int Client::WaitForServers(int count, double timeout_s) {
  const auto until = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
  while (true) {
    int alive = 0;
    {
      std::lock_guard<std::mutex> lock(impl_->mutex);
      for (const auto& [id, info] : impl_->servers) alive += info.alive ? 1 : 0;
    }
    if (alive >= count || Clock::now() >= until) return alive;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

std::string RobotName(const std::string& urdf_path) {
  if (urdf_path.empty() || urdf_path == DefaultRobotPath() || urdf_path == movement::DefaultRobotDescriptionPath())
    return "";
  return std::filesystem::path(urdf_path).stem().string();
}

}  // namespace motif::dds
