// motif request: send a movement request to a `motif serve` on the DDS domain.
#include "model/error.h"
#include "service/cli/command.h"
#include "service/dds/client.h"
#include "service/movement_request.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <unistd.h>

namespace motif::cli {
namespace {

struct RequestOptions {
  std::string request;
  double timeout = 60.0;
  int domain = 0;
  bool json = false;
  std::string output;
  bool progress = false;
  std::string id;
  double deadline = 0.0;
  std::string solver;
};

int RunRequest(const RequestOptions& o) {
  if (!(o.timeout > 0)) throw InputError("--timeout: expected a number of seconds > 0");
  if (!(o.deadline >= 0)) throw InputError("--deadline: expected a number of seconds >= 0");
  nlohmann::json result;
  MovementRequest request;
  try {
    request = LoadRequest(o.request);
    if (!o.solver.empty()) UseBackend(request, o.solver);
  } catch (const InputError& e) {
    result = InvalidResult(o.request, e.what());
    if (o.json) std::printf("%s\n", result.dump().c_str());
    std::fprintf(stderr, "motif request: error: %s\n", e.what());
    return 2;
  }
  const bool live = o.progress && isatty(STDERR_FILENO);
  dds::ClientOptions co;
  co.domain = o.domain;
  dds::Client client(co);
  dds::SubmitOptions so;
  so.request_id = o.id;
  so.deadline = o.deadline;
  if (live)
    so.on_progress = [](const dds::ProgressInfo& p) {
      std::fprintf(stderr, "\r  iteration %4d   cost %-14.8g  elapsed %6.2f s  (%s)   ", p.iteration, p.cost, p.elapsed,
                   p.server_id.c_str());
      std::fflush(stderr);
    };
  const std::string id = client.Submit(request, std::move(so));
  const std::optional<dds::Answer> answer = client.Wait(id, o.timeout);
  if (live) std::fprintf(stderr, "\n");
  if (!answer) {
    std::fprintf(stderr, "motif request: no server answered within %g s (request '%s', domain %d)\n", o.timeout,
                 id.c_str(), o.domain);
    return 3;
  }
  result = answer->result;
  if (!o.output.empty()) {
    std::ofstream out(o.output);
    if (!out) throw InputError("--output: cannot write '" + o.output + "'");
    out << result.dump(1) << "\n";
  }
  if (o.json) {
    std::printf("%s\n", result.dump().c_str());
  } else {
    std::printf("request   %s  (id %s)\n", result.value("name", "").c_str(), id.c_str());
    std::printf("server    %s, %.3f s from receipt to result\n", answer->server_id.c_str(), answer->server_time_s);
    std::printf("status    %s  (%s)\n", result.value("status", "").c_str(), result.value("message", "").c_str());
    if (result.contains("cost")) {
      std::printf("cost      %.9g (initial %.9g)\n", result["cost"].value("total", NAN),
                  result["initial_cost"].value("total", NAN));
      const auto& st = result["stats"];
      std::printf("iterations %d, wall time %.3f s\n", st.value("iterations", 0), st.value("wall_time_s", 0.0));
    }
  }
  return ExitStatus(result);
}

Runner Setup(CLI::App& app) {
  auto o = std::make_shared<RequestOptions>();
  app.add_option("request", o->request, "request JSON file, as for motif solve (scene and primitive are sent inline)")
      ->required();
  app.add_option("--timeout", o->timeout, "seconds to wait for the answer (default 60)");
  app.add_option("--domain", o->domain, "DDS domain id (default 0)");
  app.add_flag("--json", o->json, "print the result JSON (the same as motif solve --json)");
  app.add_option("-o,--output", o->output, "also write the result JSON to this file");
  app.add_flag("--progress", o->progress, "show a live progress line (iteration, cost, elapsed) on a terminal");
  app.add_option("--id", o->id, "request id (default <host>:<pid>:0/0); an id answered before is answered again from the server's cache");
  app.add_option("--deadline", o->deadline, "seconds: the server returns the best via-points so far then (status time limit)");
  app.add_option("--solver", o->solver, "backend (overrides the request, as for motif solve)");
  app.footer("Exit status: 0 converged, 1 another status, 2 invalid input, 3 no server answered within --timeout.\n"
             "Uses CYCLONEDDS_URI for the DDS configuration (service/dds/cyclonedds-loopback.xml: this host only).");
  return [o] { return RunRequest(*o); };
}

MOTIF_COMMAND("request", "request an optimised movement from a motif serve over DDS", Setup);

}  // namespace
}  // namespace motif::cli
