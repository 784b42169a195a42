#pragma once
/// C++ client of the optimisation service (`motif serve`), for `motif request`, benchmarks
/// and other programs of this project.
///
///   dds::Client client({.domain = 7});
///   std::string id = client.Submit(request, {.on_progress = [](const dds::ProgressInfo& p) {...}});
///   std::optional<dds::Answer> a = client.Wait(id, 30.0);   // nullopt: no answer in time
///   client.Cancel(id);                                       // answered with "cancelled"
///
/// Submit never blocks: the request goes to the least-loaded live server as soon as one is
/// known (ServerStatus) — for a request that names a robot, among the servers that serve it
/// (ServerStatus.robots; any server if none does) — and is re-sent to another when that
/// server's liveliness is lost.
/// Thread-safe; one background thread per Client reads results, progress and status.
#include "service/dds/convert.h"

#include <functional>
#include <memory>
#include <optional>
#include <string>

namespace motif::dds {

struct ProgressInfo {
  std::string request_id, server_id;
  int iteration = 0;
  double cost = 0.0;
  double elapsed = 0.0;  ///< s since the server received the request
};

struct Answer {
  nlohmann::json result;    ///< the result JSON of `motif solve`
  std::string server_id;    ///< who answered
  double server_time_s = 0; ///< receipt to result on that server
};

struct ClientOptions {
  int domain = 0;
  std::string client_id;    ///< default "<host>:<pid>:<n>"
};

struct SubmitOptions {
  std::string request_id;   ///< default "<client_id>/<n>"; reuse an id to fetch its result again
  double deadline = 0.0;    ///< s after the server receives it, 0 = none
  std::string robot;        ///< robot name on the server; default: the URDF's file stem
                            ///< ("" = the server's default robot for the bundled humanoid)
  std::string scene_name, primitive_name;  ///< send by name instead of inline
  std::function<void(const ProgressInfo&)> on_progress;  ///< called on the client's thread
};

class Client {
 public:
  explicit Client(ClientOptions options = {});
  ~Client();
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  const std::string& client_id() const;
  /// Sends a request (converted by RequestToIdl); returns its request id.
  std::string Submit(const MovementRequest& request, SubmitOptions options = {});
  /// Sends an already-built typed request as it is (the client sets only request_id when
  /// empty, client_id and server_id): for tests of the server's validation.
  std::string SubmitTyped(motif_MovementRequest* request, std::function<void(const ProgressInfo&)> on_progress = {});
  /// Waits up to `timeout_s` for the answer (kept until taken; Wait again returns it again).
  std::optional<Answer> Wait(const std::string& request_id, double timeout_s);
  /// Asks the server to stop the request (it answers "cancelled").
  void Cancel(const std::string& request_id);
  /// Forgets a request (its answer is no longer awaited or kept).
  void Forget(const std::string& request_id);
  /// Blocks until at least `count` live servers are known, up to `timeout_s`; returns the count.
  int WaitForServers(int count, double timeout_s);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The robot name a client sends for a request's URDF path: "" for the bundled humanoid,
/// else the file's stem.
std::string RobotName(const std::string& urdf_path);

}  // namespace motif::dds
