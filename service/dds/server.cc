#include "service/dds/server.h"

#include "model/error.h"
#include "service/dds/worker.h"

#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <deque>
#include <fcntl.h>
#include <map>
#include <optional>
#include <poll.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

namespace motif::dds {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

constexpr double kProgressPeriod = 0.1;   // s: at most 10 Hz per request
constexpr double kStatusPeriod = 0.25;    // s
constexpr double kDeadlineGrace = 0.06;   // s after a deadline before the worker is killed
constexpr double kShutdownGrace = 2.0;    // s for running requests at shutdown

struct Job {
  std::string id, client_id, name;
  PortableRequest request;
  Clock::time_point received;
  std::optional<Clock::time_point> deadline;
  int attempts = 0;
};

struct Worker {
  pid_t pid = -1;
  int in = -1, out = -1, log = -1;
  std::string out_buf, log_buf;
  std::optional<Job> job;
  int iteration = -1;
  double cost = 0.0;
  bool progress_new = false;
  Clock::time_point last_progress{};
};

struct Cached {
  json result;
  std::string client_id;
  double server_time = 0.0;
};

std::string DescribeExit(int status) {
  if (WIFSIGNALED(status)) return "killed by signal " + std::to_string(WTERMSIG(status));
  if (WIFEXITED(status)) return "exited with status " + std::to_string(WEXITSTATUS(status));
  return "stopped";
}

void OnDataAvailable(dds_entity_t, void* arg) {
  const int fd = *static_cast<int*>(arg);
  const char c = 'd';
  [[maybe_unused]] const ssize_t n = write(fd, &c, 1);
}

}  // namespace

struct Server::Impl {
  explicit Impl(ServerOptions opts) : o(std::move(opts)), domain(o.domain) {
    if (pipe2(wake, O_CLOEXEC | O_NONBLOCK) != 0) throw std::runtime_error("pipe2 failed");
    listener = dds_create_listener(&wake[1]);
    dds_lset_data_available(listener, OnDataAvailable);
    request_reader = domain.Reader(TopicKind::kRequest, listener);
    cancel_reader = domain.Reader(TopicKind::kCancel, listener);
    status_reader = domain.Reader(TopicKind::kStatus);
    result_writer = domain.Writer(TopicKind::kResult, o.cache);
    progress_writer = domain.Writer(TopicKind::kProgress);
    status_writer = domain.Writer(TopicKind::kStatus);
    workers.resize(static_cast<std::size_t>(std::max(1, o.workers)));
    for (Worker& w : workers) Spawn(w);
  }

  ~Impl() {
    for (Worker& w : workers) Stop(w, true);
    request_reader.Reset();
    cancel_reader.Reset();
    dds_delete_listener(listener);
    close(wake[0]);
    close(wake[1]);
  }

  // ---- workers

  void Spawn(Worker& w) {
    int a[2], b[2], c[2];
    if (pipe2(a, O_CLOEXEC) || pipe2(b, O_CLOEXEC) || pipe2(c, O_CLOEXEC)) throw std::runtime_error("pipe2 failed");
    const std::string exe = o.executable;
    const char* argv[] = {exe.c_str(), "serve", "--worker", nullptr};
    const pid_t parent = getpid();
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error("fork failed");
    if (pid == 0) {
      // Child: only async-signal-safe calls until exec.
      prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (getppid() != parent) _exit(1);
      dup2(a[0], 0);
      dup2(c[1], 1);
      dup2(b[1], 3);
      for (int fd : {0, 1, 3}) fcntl(fd, F_SETFD, 0);
      execv(exe.c_str(), const_cast<char* const*>(argv));
      _exit(127);
    }
    close(a[0]);
    close(b[1]);
    close(c[1]);
    w = Worker{};
    w.pid = pid;
    w.in = a[1];
    w.out = b[0];
    w.log = c[0];
    fcntl(w.out, F_SETFL, O_NONBLOCK);
    fcntl(w.log, F_SETFL, O_NONBLOCK);
    // The robots this server serves, loaded once by the worker before its first request.
    json preload = json::array();
    for (const auto& [name, path] : o.catalogue.robots) preload.push_back(path);
    WriteFrame(w.in, json{{"preload", preload}});  // a dead worker is noticed by its EOF
  }

  // Ends a worker process (SIGKILL when `kill`, else closes its stdin) and reaps it.
  int Stop(Worker& w, bool kill_it) {
    int status = 0;
    if (w.pid <= 0) return status;
    if (w.in >= 0) close(w.in);
    w.in = -1;
    if (kill_it) kill(w.pid, SIGKILL);
    while (waitpid(w.pid, &status, 0) < 0 && errno == EINTR) {
    }
    if (w.out >= 0) close(w.out);
    if (w.log >= 0) close(w.log);
    w.out = w.log = -1;
    w.pid = -1;
    return status;
  }

  void Restart(Worker& w) {
    Stop(w, true);
    Spawn(w);
  }

  bool Dispatch(Worker& w, Job job) {
    json line{{"id", job.id}, {"request", job.request.request}, {"poses", job.request.poses}};
    if (job.deadline) line["deadline_in"] = Seconds(Clock::now(), *job.deadline);
    const bool written = WriteFrame(w.in, line);
    w.job = std::move(job);
    w.iteration = -1;
    w.progress_new = false;
    w.last_progress = {};
    // A failed write means the worker died; its EOF is handled in ReadWorker.
    return written;
  }

  // ---- answers

  void Publish(const std::string& id, const Cached& c) {
    Sample<motif_MovementResult> s(&motif_MovementResult_desc);
    ResultToIdl(c.result, id, c.client_id, o.server_id, c.server_time, s.get());
    const dds_return_t rc = dds_write(result_writer.get(), s.get());
    if (rc < 0) std::fprintf(stderr, "motif serve: writing the result of '%s' failed: %s\n", id.c_str(), dds_strretcode(rc));
  }

  void Answer(const std::string& id, const std::string& client_id, Clock::time_point received, json result) {
    Cached c{std::move(result), client_id, Seconds(received, Clock::now())};
    if (o.verbose)
      std::fprintf(stderr, "motif serve: %s: %s (%.3f s)\n", id.c_str(), c.result.value("status", "").c_str(),
                   c.server_time);
    Publish(id, c);
    if (!cache.count(id)) cache_order.push_back(id);
    cache[id] = std::move(c);
    while (static_cast<int>(cache_order.size()) > std::max(1, o.cache)) {
      // Evicted results are unregistered, so the writer no longer keeps them for late readers.
      Sample<motif_MovementResult> key(&motif_MovementResult_desc);
      key->request_id = dds_string_dup(cache_order.front().c_str());
      dds_unregister_instance(result_writer.get(), key.get());
      cache.erase(cache_order.front());
      cache_order.pop_front();
    }
    status_dirty = true;
  }

  static json Header(const std::string& name, const char* status, const std::string& message) {
    return json{{"name", name}, {"status", status}, {"message", message}};
  }

  // ---- DDS input

  void UpdateServers() {
    Loan loan(status_reader.get(), 64);
    for (int i = 0; i < loan.size(); ++i) {
      const std::string id = Str(loan.at<motif_ServerStatus>(i).server_id);
      if (id.empty()) continue;
      servers[id] = loan.info(i).instance_state == DDS_IST_ALIVE;
    }
  }

  bool Addressed(const std::string& server_id) {
    if (server_id == o.server_id) return true;
    if (!server_id.empty()) return false;
    UpdateServers();
    for (const auto& [id, alive] : servers)
      if (alive && id < o.server_id) return false;
    return true;
  }

  bool Known(const std::string& id) const {
    for (const Job& j : queue)
      if (j.id == id) return true;
    for (const Worker& w : workers)
      if (w.job && w.job->id == id) return true;
    return false;
  }

  void TakeRequests(bool stopping) {
    while (true) {
      Loan loan(request_reader.get(), 16);
      if (loan.size() == 0) return;
      for (int i = 0; i < loan.size(); ++i) {
        if (!loan.valid(i)) continue;
        const Clock::time_point now = Clock::now();
        const motif_MovementRequest& in = loan.at<motif_MovementRequest>(i);
        const std::string id = Str(in.request_id), client = Str(in.client_id);
        if (!Addressed(Str(in.server_id))) continue;
        ++received_count;
        if (cache.count(id)) {  // repeated id: answered from the cache, not solved again
          Publish(id, cache.at(id));
          continue;
        }
        if (Known(id)) continue;  // a re-send of a request being solved
        const std::string name = Str(in.name).empty() ? id : Str(in.name);
        if (stopping) {
          Answer(id, client, now, Header(name, "rejected", "server '" + o.server_id + "' is shutting down"));
          continue;
        }
        Job job;
        try {
          const MovementRequest r = ValidateIdl(in, o.catalogue, &job.request);
          job.name = r.name;
        } catch (const InputError& e) {
          Answer(id, client, now, Header(name, "invalid input", e.what()));
          continue;
        } catch (const std::exception& e) {
          Answer(id, client, now, Header(name, "invalid input", std::string("request '") + id + "': " + e.what()));
          continue;
        }
        if (static_cast<int>(queue.size()) >= o.max_queue) {
          Answer(id, client, now,
                 Header(name, "rejected", "queue full: " + std::to_string(o.max_queue) + " requests waiting (--max-queue)"));
          continue;
        }
        job.id = id;
        job.client_id = client;
        job.received = now;
        if (in.deadline > 0) job.deadline = now + std::chrono::duration_cast<Clock::duration>(
                                                      std::chrono::duration<double>(in.deadline));
        queue.push_back(std::move(job));
        status_dirty = true;
      }
    }
  }

  void TakeCancels() {
    while (true) {
      Loan loan(cancel_reader.get(), 16);
      if (loan.size() == 0) return;
      for (int i = 0; i < loan.size(); ++i) {
        if (!loan.valid(i)) continue;
        Cancel(Str(loan.at<motif_Cancel>(i).request_id), "cancelled by the client");
      }
    }
  }

  void Cancel(const std::string id, const std::string& why) {  // id by value: it may live in the job
    for (auto it = queue.begin(); it != queue.end(); ++it)
      if (it->id == id) {
        Answer(id, it->client_id, it->received, Header(it->name, "cancelled", why));
        queue.erase(it);
        return;
      }
    for (Worker& w : workers)
      if (w.job && w.job->id == id) {
        Job job = std::move(*w.job);
        w.job.reset();
        Restart(w);
        Answer(id, job.client_id, job.received, Header(job.name, "cancelled", why));
        return;
      }
  }

  // ---- worker output

  void ParseLog(Worker& w) {
    std::size_t pos;
    while ((pos = w.log_buf.find('\n')) != std::string::npos) {
      const std::string line = w.log_buf.substr(0, pos);
      w.log_buf.erase(0, pos + 1);
      int it = 0;
      double cost = 0.0;
      char tail = 0;
      // Ipopt iteration rows: "  12  1.2345678e+01 0.00e+00 ..." (restoration rows "12r" skipped).
      if (std::sscanf(line.c_str(), "%d%c%lf", &it, &tail, &cost) == 3 && tail == ' ' && std::isfinite(cost)) {
        w.iteration = it;
        w.cost = cost;
        w.progress_new = true;
      }
    }
    if (w.log_buf.size() > 65536) w.log_buf.clear();
  }

  // Returns false when the worker's result pipe is at EOF (the worker died).
  bool ReadWorker(Worker& w) {
    char buf[65536];
    while (true) {
      const ssize_t n = read(w.log, buf, sizeof buf);
      if (n <= 0) break;
      w.log_buf.append(buf, static_cast<std::size_t>(n));
    }
    ParseLog(w);
    bool eof = false;
    while (true) {
      const ssize_t n = read(w.out, buf, sizeof buf);
      if (n == 0) {
        eof = true;
        break;
      }
      if (n < 0) break;
      w.out_buf.append(buf, static_cast<std::size_t>(n));
    }
    while (true) {
      json line;
      try {
        if (!TakeFrame(w.out_buf, line)) break;
      } catch (const InputError&) {
        line = json::object();
      }
      if (!w.job) continue;
      Job job = std::move(*w.job);
      w.job.reset();
      json result = line.contains("result") ? line["result"]
                                            : Header(job.name, "failed", "the worker sent a malformed result");
      Answer(job.id, job.client_id, job.received, std::move(result));
    }
    return !eof;
  }

  void WorkerDied(Worker& w) {
    const int status = Stop(w, true);
    if (w.job) {
      Job job = std::move(*w.job);
      w.job.reset();
      ++job.attempts;
      std::fprintf(stderr, "motif serve: worker %s while solving '%s'%s\n", DescribeExit(status).c_str(), job.id.c_str(),
                   job.attempts < 2 ? "; running it again" : "");
      if (job.attempts < 2)
        queue.push_front(std::move(job));
      else
        Answer(job.id, job.client_id, job.received,
               Header(job.name, "failed", "the worker process died twice while solving (" + DescribeExit(status) + ")"));
    }
    Spawn(w);
  }

  // ---- periodic

  void PublishProgress(Clock::time_point now) {
    for (Worker& w : workers) {
      if (!w.job || !w.progress_new || Seconds(w.last_progress, now) < kProgressPeriod) continue;
      motif_Progress p{};
      std::string id = w.job->id;
      p.request_id = id.data();
      p.server_id = o.server_id.data();
      p.iteration = w.iteration;
      p.cost = w.cost;
      p.elapsed = Seconds(w.job->received, now);
      dds_write(progress_writer.get(), &p);
      w.progress_new = false;
      w.last_progress = now;
    }
  }

  void PublishStatus(Clock::time_point now, bool force = false) {
    if (!force && !status_dirty && Seconds(last_status, now) < kStatusPeriod) return;
    if (!force && Seconds(last_status, now) < 0.02) return;  // coalesce bursts of changes
    Sample<motif_ServerStatus> s(&motif_ServerStatus_desc);
    s->server_id = dds_string_dup(o.server_id.c_str());
    s->workers = static_cast<int32_t>(workers.size());
    s->queued = static_cast<int32_t>(queue.size());
    int busy = 0;
    for (const Worker& w : workers) busy += w.job ? 1 : 0;
    s->busy = busy;
    s->max_queue = o.max_queue;
    auto names = [](const auto& m) {
      std::vector<std::string> v;
      for (const auto& e : m) v.push_back(e.first);
      return v;
    };
    auto put = [](auto& seq, const std::vector<std::string>& v) {
      seq._buffer = v.empty() ? nullptr : static_cast<char**>(dds_alloc(v.size() * sizeof(char*)));
      for (std::size_t i = 0; i < v.size(); ++i) seq._buffer[i] = dds_string_dup(v[i].c_str());
      seq._length = seq._maximum = static_cast<uint32_t>(v.size());
      seq._release = true;
    };
    put(s->robots, names(o.catalogue.robots));
    put(s->primitives, names(o.catalogue.primitives));
    put(s->scenes, names(o.catalogue.scenes));
    dds_write(status_writer.get(), s.get());
    last_status = now;
    status_dirty = false;
  }

  void Deadlines(Clock::time_point now) {
    for (auto it = queue.begin(); it != queue.end();) {
      if (it->deadline && now >= *it->deadline) {
        Answer(it->id, it->client_id, it->received, Header(it->name, "time limit", "the deadline passed while queued"));
        it = queue.erase(it);
      } else {
        ++it;
      }
    }
    for (Worker& w : workers) {
      if (!w.job || !w.job->deadline || Seconds(*w.job->deadline, now) < kDeadlineGrace) continue;
      Job job = std::move(*w.job);
      w.job.reset();
      Restart(w);
      Answer(job.id, job.client_id, job.received,
             Header(job.name, "time limit", "the deadline passed and the solve had not stopped; no via-points"));
    }
  }

  void DispatchQueued() {
    for (Worker& w : workers) {
      if (w.job || queue.empty()) continue;
      Job job = std::move(queue.front());
      queue.pop_front();
      Dispatch(w, std::move(job));
      status_dirty = true;
    }
  }

  double NextTimeout(Clock::time_point now) const {
    double t = kStatusPeriod;
    for (const Worker& w : workers) {
      if (!w.job) continue;
      if (w.progress_new) t = std::min(t, kProgressPeriod - Seconds(w.last_progress, now));
      if (w.job->deadline) t = std::min(t, Seconds(now, *w.job->deadline) + kDeadlineGrace);
    }
    for (const Job& j : queue)
      if (j.deadline) t = std::min(t, Seconds(now, *j.deadline));
    return std::max(t, 0.001);
  }

  int Loop(const std::atomic<bool>& stop) {
    bool stopping = false;
    Clock::time_point stop_at{};
    PublishStatus(Clock::now(), true);
    while (true) {
      const Clock::time_point now = Clock::now();
      std::vector<pollfd> fds{{wake[0], POLLIN, 0}};
      for (const Worker& w : workers) {
        fds.push_back({w.out, POLLIN, 0});
        fds.push_back({w.log, POLLIN, 0});
      }
      const int timeout_ms = static_cast<int>(std::ceil(NextTimeout(now) * 1000));
      poll(fds.data(), fds.size(), std::min(timeout_ms, 100));
      char drain[256];
      while (read(wake[0], drain, sizeof drain) > 0) {
      }
      if (stop.load() && !stopping) {
        stopping = true;
        stop_at = Clock::now();
        while (!queue.empty()) {
          Job job = std::move(queue.front());
          queue.pop_front();
          Answer(job.id, job.client_id, job.received, Header(job.name, "cancelled", "server '" + o.server_id + "' is shutting down"));
        }
      }
      for (std::size_t i = 0; i < workers.size(); ++i) {
        const short re = fds[1 + 2 * i].revents, rl = fds[2 + 2 * i].revents;
        if (!re && !rl) continue;
        if (!ReadWorker(workers[i])) WorkerDied(workers[i]);
      }
      TakeCancels();
      TakeRequests(stopping);
      const Clock::time_point t = Clock::now();
      Deadlines(t);
      if (!stopping) DispatchQueued();
      PublishProgress(t);
      PublishStatus(t);
      if (stopping) {
        bool busy = false;
        for (const Worker& w : workers) busy |= w.job.has_value();
        if (busy && Seconds(stop_at, t) > kShutdownGrace)
          for (Worker& w : workers)
            if (w.job) Cancel(w.job->id, "server '" + o.server_id + "' is shutting down");
        if (!busy) break;
      }
    }
    for (Worker& w : workers) Stop(w, false);
    // Results stay readable for a moment: give reliable delivery of the last ones a chance.
    dds_sleepfor(DDS_MSECS(50));
    return 0;
  }

  ServerOptions o;
  Domain domain;
  int wake[2] = {-1, -1};
  dds_listener_t* listener = nullptr;
  Entity request_reader, cancel_reader, status_reader;
  Entity result_writer, progress_writer, status_writer;
  std::vector<Worker> workers;
  std::deque<Job> queue;
  std::map<std::string, Cached> cache;
  std::deque<std::string> cache_order;
  std::map<std::string, bool> servers;
  Clock::time_point last_status{};
  bool status_dirty = true;
  long long received_count = 0;
};

Server::Server(ServerOptions options) {
  std::signal(SIGPIPE, SIG_IGN);
  impl_ = new Impl(std::move(options));
}

Server::~Server() { delete impl_; }

int Server::Run(const std::atomic<bool>& stop) { return impl_->Loop(stop); }

void Server::Wake() {
  const char c = 's';
  [[maybe_unused]] const ssize_t n = write(impl_->wake[1], &c, 1);
}

}  // namespace motif::dds
