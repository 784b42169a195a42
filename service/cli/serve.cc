// motif serve: the DDS optimisation server (supervisor + worker processes).
#include "model/error.h"
#include "service/cli/command.h"
#include "service/dds/server.h"
#include "service/dds/worker.h"

#include <atomic>
#include <climits>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <unistd.h>

namespace motif::cli {
namespace {

struct ServeOptions {
  int workers = 2;
  int domain = 0;
  std::vector<std::string> robots;
  std::string primitives;
  std::string scenes;
  int max_queue = 64;
  int cache = 64;
  std::string id;
  bool verbose = false;
  bool worker = false;
};

std::atomic<bool> g_stop{false};
dds::Server* g_server = nullptr;  // set while Run() is active, for the signal handler only

void OnSignal(int) {
  g_stop = true;
  if (g_server) g_server->Wake();
}

std::string SelfExe() {
  char buf[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) throw InputError("cannot find the motif executable (/proc/self/exe)");
  buf[n] = 0;
  return buf;
}

int RunServe(const ServeOptions& o) {
  if (o.worker) return dds::RunWorker(0, 3);
  if (o.workers < 1 || o.workers > 64) throw InputError("--workers: expected 1 .. 64, got " + std::to_string(o.workers));
  if (o.max_queue < 0) throw InputError("--max-queue: expected >= 0");
  if (o.cache < 1) throw InputError("--cache: expected >= 1");
  if (o.domain < 0 || o.domain > 230) throw InputError("--domain: expected 0 .. 230, got " + std::to_string(o.domain));
  dds::ServerOptions so;
  so.workers = o.workers;
  so.domain = o.domain;
  so.max_queue = o.max_queue;
  so.cache = o.cache;
  so.verbose = o.verbose;
  so.executable = SelfExe();
  if (o.id.empty()) {
    char host[256] = {};
    gethostname(host, sizeof host - 1);
    so.server_id = std::string(host) + ":" + std::to_string(getpid());
  } else {
    so.server_id = o.id;
  }
  so.catalogue.AddRobot("humanoid", movement::DefaultRobotDescriptionPath());
  for (const std::string& r : o.robots) {
    const auto eq = r.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == r.size())
      throw InputError("--robot: expected NAME=URDF, got '" + r + "'");
    so.catalogue.AddRobot(r.substr(0, eq), r.substr(eq + 1));
  }
  so.catalogue.AddPrimitives(o.primitives.empty() ? dds::DefaultPrimitiveDirectory() : o.primitives);
  so.catalogue.AddScenes(o.scenes.empty() ? SceneDirectory() : o.scenes);

  dds::Server server(std::move(so));
  struct sigaction sa {};
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  g_server = &server;
  if (isatty(STDERR_FILENO))
    std::fprintf(stderr, "motif serve: domain %d, %d workers; Ctrl-C stops\n", o.domain, o.workers);
  const int rc = server.Run(g_stop);
  g_server = nullptr;
  return rc;
}

Runner Setup(CLI::App& app) {
  auto o = std::make_shared<ServeOptions>();
  app.add_option("--workers", o->workers, "worker processes solving at the same time (default 2)");
  app.add_option("--domain", o->domain, "DDS domain id (default 0)");
  app.add_option("--robot", o->robots, "NAME=URDF: a robot to serve (repeatable; 'humanoid' is always served)");
  app.add_option("--primitives", o->primitives, "directory of *.primitive.json served by name (default: service/requests)");
  app.add_option("--scenes", o->scenes, "directory of scene *.json served by name (default: the bundled scenes)");
  app.add_option("--max-queue", o->max_queue, "requests waiting for a worker; more are answered 'rejected' (default 64)");
  app.add_option("--cache", o->cache, "results kept for repeated request ids and late readers (default 64)");
  app.add_option("--id", o->id, "server id on the domain (default <host>:<pid>)");
  app.add_flag("-v,--verbose", o->verbose, "one line per answered request on stderr");
  app.add_flag("--worker", o->worker, "internal: run as a worker process of a server")->group("");
  app.footer("Uses CYCLONEDDS_URI for the DDS configuration (service/dds/cyclonedds-loopback.xml: this host only).\n"
             "SIGINT/SIGTERM: stops taking requests, answers every request it holds, exits 0.");
  return [o] { return RunServe(*o); };
}

MOTIF_COMMAND("serve", "serve optimised movements over DDS (worker processes, queue, cache, progress, cancel)", Setup);

}  // namespace
}  // namespace motif::cli
