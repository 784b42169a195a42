#include "service/dds/worker.h"

#include "model/error.h"

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <unistd.h>

namespace motif::dds {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

bool WriteAll(int fd, const std::string& text) {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = write(fd, text.data() + done, text.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    done += static_cast<std::size_t>(n);
  }
  return true;
}

}  // namespace

bool WriteFrame(int fd, const json& message) { return WriteAll(fd, EncodeFrame(message)); }

std::string EncodeFrame(const json& message) {
  const std::vector<std::uint8_t> body = json::to_cbor(message);
  std::string frame(8 + body.size(), '\0');
  const std::uint64_t n = body.size();
  for (int i = 0; i < 8; ++i) frame[i] = static_cast<char>((n >> (8 * i)) & 0xff);
  std::memcpy(frame.data() + 8, body.data(), body.size());
  return frame;
}

bool TakeFrame(std::string& buffer, json& message, std::size_t max_bytes) {
  if (buffer.size() < 8) return false;
  std::uint64_t n = 0;
  for (int i = 0; i < 8; ++i) n |= static_cast<std::uint64_t>(static_cast<unsigned char>(buffer[i])) << (8 * i);
  if (n > max_bytes) {
    buffer.clear();
    throw InputError("worker pipe: a frame of " + std::to_string(n) + " bytes, expected at most " +
                     std::to_string(max_bytes));
  }
  if (buffer.size() < 8 + n) return false;
  const auto* b = reinterpret_cast<const std::uint8_t*>(buffer.data() + 8);
  try {
    message = json::from_cbor(b, b + n);
  } catch (const json::exception& e) {
    buffer.erase(0, 8 + n);
    throw InputError(std::string("worker pipe: malformed frame: ") + e.what());
  }
  buffer.erase(0, 8 + n);
  return true;
}

namespace {
double Num(const json& j, const char* key, double fallback) {
  return j.is_object() && j.contains(key) && j.at(key).is_number() ? j.at(key).get<double>() : fallback;
}
}  // namespace

void RecheckResult(json& r) {
  if (r.value("status", "") != "converged") return;
  // The movement layer re-checks already (movement.h, 8.): this is the server's own guard, with
  // the same statuses, for a result whose numbers contradict its "converged".
  const json& check = r.contains("check") ? r["check"] : json();
  const double required = r.value("clearance", 0.0);
  const double clearance = Num(r, "min_clearance", INFINITY);
  const double margin = Num(r, "joint_limit_margin", INFINITY);
  const bool clearance_failed = check.is_object() ? !check.value("held", true) : clearance < required;
  if (clearance_failed) {
    r["status"] = "clearance not held";
    r["message"] = "re-check after convergence: clearance " +
                   std::to_string(Num(check, "distance", clearance)) +
                   " m along the path is below the required " + std::to_string(required) + " m";
  } else if (margin < 0) {
    r["status"] = "joint limit crossed";
    r["message"] = "re-check after convergence: a joint limit is exceeded (margin " + std::to_string(margin) + ")";
  }
}

json SolveJob(const PortableRequest& pr, const std::string& source, double deadline_in) {
  const Clock::time_point t0 = Clock::now();
  std::string name = source;
  try {
    MovementRequest r = Materialise(pr, source);
    name = r.name;
    // Ipopt's iteration lines on stdout are the progress the server reads.
    if (r.solver.name == "ipopt" && !r.solver.extra.count("print_level")) r.solver.extra["print_level"] = "5";
    std::unique_ptr<MovementSession> s;
    if (deadline_in >= 0) {
      s = BuildSession(r);
      // Time around the solve: one detailed evaluation and a clearance pass before it, one
      // evaluation and two passes after; measured here once.
      const Clock::time_point e0 = Clock::now();
      const auto detailed = s->problem->EvaluateDetailed(s->problem->initial());
      MinimumClearance(*s, detailed.rollout.q);
      const double eval = Seconds(e0, Clock::now());
      const double around = 2.5 * eval + 0.005;
      // The backend checks its time limit once per iteration, so stop one iteration early:
      // about 3 rollouts with the adjoint gradient, 2n + 2 with finite differences.
      const double iteration = eval * (r.gradient == opt::GradientMode::kAdjoint
                                           ? 3.0
                                           : 2.0 * s->problem->num_variables() + 2.0);
      // And 20 ms for the way back (pipe, conversions, DDS) to the client.
      const double left = deadline_in - Seconds(t0, Clock::now()) - around - iteration - 0.02;
      const double limit = std::max(left, 1e-3);
      // The movement was built with the request's limit: cut the one its solve uses.
      s->movement->LimitSolveTime(limit);
      s->request.solver.time_limit = s->movement->spec().solver.time_limit;
    } else {
      s = BuildSession(r);
    }
    json result = SolveRequest(*s);
    RecheckResult(result);
    return result;
  } catch (const InputError& e) {
    return InvalidResult(name, e.what());
  } catch (const std::exception& e) {
    return json{{"name", name}, {"status", "failed"}, {"message", std::string("internal error: ") + e.what()}};
  }
}

int RunWorker(int in_fd, int out_fd) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  std::string buffer;
  char buf[65536];
  while (true) {
    json job;
    bool have = false;
    try {
      have = TakeFrame(buffer, job);
    } catch (const InputError& e) {
      std::fprintf(stderr, "motif serve --worker: %s\n", e.what());
      return 3;
    }
    if (!have) {
      const ssize_t n = read(in_fd, buf, sizeof buf);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) return 3;
      if (n == 0) return buffer.empty() ? 0 : 3;  // EOF (mid-frame: the server died)
      buffer.append(buf, static_cast<std::size_t>(n));
      continue;
    }
    if (job.contains("preload")) {
      // Robots loaded once per worker process (SharedRobot) before the first request needs them.
      for (const json& path : job["preload"]) {
        try {
          SharedRobot(path.get<std::string>());
        } catch (const std::exception& e) {
          std::fprintf(stderr, "motif serve --worker: preloading %s: %s\n", path.dump().c_str(), e.what());
        }
      }
      continue;
    }
    PortableRequest pr{job.at("request"), job.at("poses")};
    const std::string id = job.at("id").get<std::string>();
    const double deadline_in = job.contains("deadline_in") ? job["deadline_in"].get<double>() : -1.0;
    json result = SolveJob(pr, "request '" + id + "'", deadline_in);
    std::fflush(stdout);
    if (!WriteFrame(out_fd, json{{"id", id}, {"result", result}})) return 3;
  }
}

}  // namespace motif::dds
