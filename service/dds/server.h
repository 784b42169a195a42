#pragma once
/// The optimisation server of `motif serve`: a supervisor process on the DDS domain and a
/// pool of worker processes (worker.h) that solve one request each at a time.
///
/// The supervisor validates every request (RequestFromIdl: ParseRequest's checks, the
/// service limits of convert.h, names) before queueing it; answers invalid ones with
/// "invalid input", a full queue with "rejected", a repeated id from its bounded result cache
/// (results stay published, transient-local, until evicted from the cache); publishes progress
/// at most 10 Hz per request; enforces deadlines (the worker's solver time limit is cut to the
/// deadline; a worker still busy 60 ms after it is killed and the request answered "time
/// limit"); cancels (kills the worker, answers "cancelled", starts a new one); notices a dead
/// worker and runs its request once more on another (then "failed"). Protocol: idl/QOS.md.
#include "service/dds/convert.h"

#include <atomic>
#include <string>

namespace motif::dds {

struct ServerOptions {
  std::string server_id;        ///< unique on the domain (default "<host>:<pid>")
  int domain = 0;
  int workers = 2;
  int max_queue = 64;           ///< queued (not yet running) requests; more are "rejected"
  int cache = 256;              ///< results kept for repeated ids and late readers
  std::string executable;       ///< the `motif` binary to start workers from (/proc/self/exe)
  Catalogue catalogue;
  bool verbose = false;         ///< one line per request on stderr
};

class Server {
 public:
  explicit Server(ServerOptions options);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  /// Serves until `stop` becomes true (checked at least every 100 ms and whenever Wake() is
  /// called): then takes no new requests, lets running ones finish for up to 2 s, cancels
  /// the rest (each answered), stops the workers. Returns 0.
  int Run(const std::atomic<bool>& stop);
  /// Async-signal-safe: wakes Run (for a signal handler after setting `stop`).
  void Wake();

 private:
  struct Impl;
  Impl* impl_;
};

}  // namespace motif::dds
