#include "service/batch/runner.h"

#include "model/error.h"

#include <poll.h>
#include <sys/prctl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/time.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>

namespace motif::batch {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) { return std::chrono::duration<double>(Clock::now() - since).count(); }

}  // namespace

std::string CheckResult(MovementSession& session, const json& result) {
  const std::string status = result.value("status", "");
  if (status != "converged") return "status " + status;
  if (!result.contains("trajectory") || !result["trajectory"].contains("q")) return "no trajectory";
  const json& qs = result["trajectory"]["q"];
  const Model& model = *session.model;
  Eigen::MatrixXd Q(model.nq(), static_cast<Eigen::Index>(qs.size()));
  for (std::size_t t = 0; t < qs.size(); ++t) {
    if (!qs[t].is_array() || static_cast<int>(qs[t].size()) != model.nq()) return "trajectory has the wrong size";
    for (int i = 0; i < model.nq(); ++i) {
      if (!qs[t][i].is_number()) return "trajectory holds a non-number";
      Q(i, static_cast<Eigen::Index>(t)) = qs[t][i].get<double>();
    }
  }
  if (!Q.allFinite()) return "trajectory not finite";
  if (!result["cost"].is_object() || !result["cost"]["total"].is_number() ||
      !std::isfinite(result["cost"]["total"].get<double>()))
    return "cost not finite";
  for (int i = 0; i < model.nq(); ++i) {
    const Coordinate& c = model.coordinate(i);
    const double lo = Q.row(i).minCoeff(), hi = Q.row(i).maxCoeff();
    if (lo < c.lower - 1e-9 || hi > c.upper + 1e-9) return "joint '" + c.name + "' outside its limits";
  }
  const double clearance = MinimumClearance(session, Q);
  const double required = result.value("clearance", session.request.clearance);
  if (clearance < required) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "clearance %.4f m < %.4f m", clearance, required);
    return buf;
  }
  return "ok";
}

json LostRecord(const std::string& request, const std::string& variant, int repeat, const std::string& message) {
  return json{{"request", request}, {"variant", variant}, {"repeat", repeat}, {"status", "failed"},
              {"message", message}, {"success", false}, {"check", "no result"}};
}

void FillRecord(json& rec, std::vector<std::pair<json, std::string>> solves) {
  json starts = json::array();
  int best_k = -1;
  bool best_ok = false;
  double best_total = std::numeric_limits<double>::infinity();
  long long iterations = 0, evaluations = 0, gradients = 0;
  double wall = 0.0;
  for (int k = 0; k < static_cast<int>(solves.size()); ++k) {
    const json& res = solves[static_cast<std::size_t>(k)].first;
    const bool ok = solves[static_cast<std::size_t>(k)].second == "ok";
    const json total_json = res.contains("cost") && res["cost"].is_object() ? res["cost"].value("total", json()) : json();
    const double total = total_json.is_number() ? total_json.get<double>() : std::numeric_limits<double>::infinity();
    starts.push_back({{"status", res.value("status", "")}, {"total", total_json}, {"success", ok}});
    const json st = res.contains("stats") ? res["stats"] : json::object();
    iterations += st.value("iterations", 0);
    evaluations += st.value("evaluations", 0);
    gradients += st.value("gradient_evaluations", 0);
    wall += st.value("wall_time_s", 0.0);
    if (best_k < 0 || (ok && !best_ok) || (ok == best_ok && total < best_total)) {
      best_k = k;
      best_ok = ok;
      best_total = total;
    }
  }
  if (best_k < 0) return;
  const json& best = solves[static_cast<std::size_t>(best_k)].first;
  for (const char* k : {"status", "message", "cost", "min_clearance", "clearance", "joint_limit_margin", "history"})
    rec[k] = best.contains(k) ? best[k] : json();
  rec["iterations"] = iterations;
  rec["evaluations"] = evaluations;
  rec["gradient_evaluations"] = gradients;
  rec["wall_time_s"] = wall;
  rec["success"] = best_ok;
  rec["check"] = solves[static_cast<std::size_t>(best_k)].second;
  rec["starts"] = starts;
  rec["best_start"] = best_k;
}

json RunOne(const MovementRequest& request, const Variant& v, int repeat, double time_limit) {
  const auto t0 = Clock::now();
  json rec{{"request", request.name}, {"variant", v.name}, {"repeat", repeat}};
  try {
    const MovementRequest r = ApplyVariant(request, v, time_limit);
    auto session = BuildSession(r);
    opt::MovementProblem& p = *session->problem;
    const Eigen::VectorXd mean = p.initial();
    std::vector<std::pair<json, std::string>> solves;
    for (int k = 0; k < v.starts; ++k) {
      if (k > 0)
        p.mutable_setup().initial =
            p.Unflatten(PerturbedStart(mean, p.lower_bounds(), p.upper_bounds(), v.spread, r.seed, k));
      json res = SolveRequest(*session);
      std::string check = CheckResult(*session, res);
      res.erase("trajectory");
      res.erase("task_trajectory");
      res.erase("clearance_trajectory");
      solves.emplace_back(std::move(res), std::move(check));
    }
    FillRecord(rec, std::move(solves));
  } catch (const InputError& e) {
    rec["status"] = opt::SolveStatusName(opt::SolveStatus::kInvalidInput);
    rec["message"] = e.what();
    rec["success"] = false;
    rec["check"] = "invalid input";
  } catch (const std::exception& e) {
    rec["status"] = opt::SolveStatusName(opt::SolveStatus::kFailed);
    rec["message"] = std::string("internal error: ") + e.what();
    rec["success"] = false;
    rec["check"] = "internal error";
  }
  rec["worker_time_s"] = Seconds(t0);
  return rec;
}

std::vector<json> RunPool(std::size_t count, const std::function<json(std::size_t)>& run,
                          const std::function<json(std::size_t, const std::string&)>& lost, const PoolOptions& o) {
  struct Worker {
    pid_t pid = -1;
    int fd = -1;
    std::size_t run = 0;
    std::string data;
    Clock::time_point start;
    bool killed = false;
    double limit = 0.0;
  };
  std::vector<json> records(count);
  std::vector<Worker> active;
  std::size_t next = 0;
  const int jobs = std::max(1, o.jobs);
  auto last_tick = Clock::now();

  auto finish = [&](Worker& w) {
    close(w.fd);
    int status = 0;
    rusage usage{};
    while (wait4(w.pid, &status, 0, &usage) < 0 && errno == EINTR) {
    }
    const double cpu = static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
                       1e-6 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
    json rec;
    std::string problem;
    if (w.killed) {
      char buf[96];
      std::snprintf(buf, sizeof buf, "worker killed after %.0f s (watchdog)", w.limit);
      problem = buf;
    } else if (WIFSIGNALED(status)) {
      problem = std::string("worker died: signal ") + std::to_string(WTERMSIG(status)) + " (" +
                strsignal(WTERMSIG(status)) + ")";
    } else if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      problem = "worker exited with status " + std::to_string(WEXITSTATUS(status)) + " without a result";
    } else {
      try {
        rec = json::parse(w.data);
        if (!rec.is_object() || !rec.contains("status")) problem = "worker wrote no result";
      } catch (const json::parse_error&) {
        problem = "worker wrote a malformed result";
      }
    }
    records[w.run] = problem.empty() ? rec : lost(w.run, problem);
    records[w.run]["cpu_time_s"] = cpu;
    if (o.on_done) o.on_done(w.run, records[w.run]);
  };

  while (next < count || !active.empty()) {
    while (next < count && static_cast<int>(active.size()) < jobs) {
      int fds[2];
      if (pipe(fds) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
      std::fflush(stdout);
      std::fflush(stderr);
      const pid_t parent = getpid();
      const pid_t pid = fork();
      if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
      if (pid == 0) {
        // Worker: solve, write the record, leave without running the parent's exit handlers.
        // It dies with the parent, so a killed benchmark leaves no solver behind.
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        if (getppid() != parent) _exit(6);
        close(fds[0]);
        for (const Worker& w : active) close(w.fd);
        std::string out;
        try {
          out = run(next).dump();
        } catch (...) {
          _exit(4);
        }
        const char* p = out.data();
        std::size_t left = out.size();
        while (left > 0) {
          const ssize_t n = write(fds[1], p, left);
          if (n < 0 && errno == EINTR) continue;
          if (n <= 0) _exit(5);
          p += n;
          left -= static_cast<std::size_t>(n);
        }
        close(fds[1]);
        _exit(0);
      }
      close(fds[1]);
      Worker w;
      w.pid = pid;
      w.fd = fds[0];
      w.run = next;
      w.start = Clock::now();
      w.limit = o.watchdog_s ? o.watchdog_s(next) : 0.0;
      active.push_back(std::move(w));
      ++next;
    }
    std::vector<pollfd> pfds;
    for (const Worker& w : active) pfds.push_back({w.fd, POLLIN, 0});
    const int n = poll(pfds.data(), pfds.size(), 200);
    if (n < 0 && errno != EINTR) throw std::runtime_error(std::string("poll: ") + std::strerror(errno));
    std::vector<std::size_t> done;
    for (std::size_t i = 0; i < active.size(); ++i) {
      Worker& w = active[i];
      if (n > 0 && (pfds[i].revents & (POLLIN | POLLHUP | POLLERR))) {
        char buf[65536];
        const ssize_t got = read(w.fd, buf, sizeof buf);
        if (got > 0) w.data.append(buf, static_cast<std::size_t>(got));
        else if (got == 0 || errno != EINTR) done.push_back(i);
        continue;
      }
      if (!w.killed && w.limit > 0 && Seconds(w.start) > w.limit) {
        kill(w.pid, SIGKILL);
        w.killed = true;
      }
    }
    for (auto it = done.rbegin(); it != done.rend(); ++it) {
      finish(active[*it]);
      active.erase(active.begin() + static_cast<std::ptrdiff_t>(*it));
    }
    if (o.on_tick && Seconds(last_tick) > 0.2) {
      o.on_tick();
      last_tick = Clock::now();
    }
  }
  return records;
}

}  // namespace motif::batch
