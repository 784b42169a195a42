#pragma once
/// Conversions between the idlc-generated C types (idl/motif.idl) and the project's own
/// request (service/movement_request.h: MovementRequest) and result (the result JSON of
/// SolveRequest), all in this one file. Round trips are exact (poses travel as matrices,
/// numbers as doubles).
///
/// Validation of a typed request (RequestFromIdl) is everything ParseRequest checks (the typed
/// request is handed to it as the equivalent JSON), plus the service's hard limits below,
/// plus the names a server can check without solving (robot, joints, bodies, scene and
/// primitive names). Every failure is an InputError whose message names the field, e.g.
/// `request 'c1/7': "dt": expected a number in [0.0001, 0.1] s, got -0.01`.
#include "service/dds/dds.h"
#include "service/movement_request.h"

#include <nlohmann/json.hpp>

#include <cstring>
#include <map>
#include <memory>
#include <string>

namespace motif::dds {

/// Hard limits of the service (checked before anything is solved or queued).
struct Limits {
  static constexpr int kMaxText = 256;            ///< characters in any name or text field
  static constexpr int kMaxDescription = 4096;    ///< characters in the scene description
  static constexpr int kMaxObjects = 64;          ///< scene objects
  static constexpr int kMaxShapes = 16;           ///< shapes per object
  static constexpr int kMaxJoints = 256;          ///< q0 entries (request and scene)
  static constexpr int kMaxAttach = 16;           ///< attach entries
  static constexpr int kMaxOptions = 32;          ///< solver options
  static constexpr int kMaxPrimitiveSteps = 2000; ///< primitive N
  static constexpr int kMaxGmmComponents = 64;    ///< primitive GMM K
  static constexpr int kMaxBic = 64;              ///< BIC record entries
  static constexpr int kMaxViaPoints = 50;        ///< K via-points
  static constexpr int kMaxHorizonSteps = 20000;  ///< duration / dt
  static constexpr double kMaxTimeLimit = 600.0;  ///< solver time limit, s
  static constexpr int kMaxIterations = 100000;   ///< solver max_iterations
  static constexpr double kMaxDeadline = 3600.0;  ///< request deadline, s
};

/// What a server knows by name: robots (name → URDF path, loaded once for name checks),
/// primitives and scenes (name → loaded).
struct Catalogue {
  std::string default_robot = "humanoid";
  std::map<std::string, std::string> robots;  ///< name → description (.json) or URDF path
  std::map<std::string, std::shared_ptr<const movement::Robot>> models;  ///< name → loaded robot
  std::map<std::string, learning::Primitive> primitives;
  std::map<std::string, Scene> scenes;
  /// Adds a robot (loads its description and URDF once per process; InputError if it cannot).
  void AddRobot(const std::string& name, const std::string& urdf);
  /// Loads every *.primitive.json (name = stem without ".primitive") / *.json scene of a dir.
  void AddPrimitives(const std::string& dir);
  void AddScenes(const std::string& dir);
};

/// The shipped primitives (service/requests), served by name by default.
std::string DefaultPrimitiveDirectory();

/// A C sample of a generated type that owns its contents (freed with dds_sample_free).
template <class T>
class Sample {
 public:
  explicit Sample(const dds_topic_descriptor_t* desc) : desc_(desc) { std::memset(&s_, 0, sizeof(T)); }
  ~Sample() { dds_sample_free(&s_, desc_, DDS_FREE_CONTENTS); }
  Sample(const Sample&) = delete;
  Sample& operator=(const Sample&) = delete;
  T* get() { return &s_; }
  const T& operator*() const { return s_; }
  T* operator->() { return &s_; }

 private:
  const dds_topic_descriptor_t* desc_;
  T s_;
};

/// Addressing of a request (the fields the project's request does not have).
struct RequestHeader {
  std::string request_id, client_id, server_id;
  std::string robot;           ///< robot name; "" = the server's default
  std::string scene_name;      ///< send the scene by name instead of inline
  std::string primitive_name;  ///< send the primitive by name instead of inline
  double deadline = 0.0;       ///< s after receipt, 0 = none
};

/// MovementRequest → typed request (`out` zeroed; it then owns what is written into it).
void RequestToIdl(const MovementRequest& request, const RequestHeader& header, motif_MovementRequest* out);
/// The header fields of a typed request.
RequestHeader HeaderFromIdl(const motif_MovementRequest& in);

/// A validated request in the form that crosses a process boundary exactly: the request JSON
/// (inline scene and primitive, as service/movement_request.h documents) plus the exact pose
/// matrices of the scene, which JSON scene poses (rpy/quat) cannot carry bit for bit.
struct PortableRequest {
  nlohmann::json request;
  nlohmann::json poses;  ///< {object: {"pose": [12], "grasp": [12] | null, "shapes": [[12], ...]}}
};

/// Typed request → PortableRequest, checking the limits, and the names against `catalogue`.
/// Throws InputError naming the field.
PortableRequest PortableFromIdl(const motif_MovementRequest& in, const Catalogue& catalogue);
/// PortableRequest → MovementRequest through ParseRequest (throws InputError naming the field).
MovementRequest Materialise(const PortableRequest& portable, const std::string& source);
/// Both: typed request → validated MovementRequest.
MovementRequest RequestFromIdl(const motif_MovementRequest& in, const Catalogue& catalogue);
/// The same, also handing out the PortableRequest it went through (for a worker process).
MovementRequest ValidateIdl(const motif_MovementRequest& in, const Catalogue& catalogue, PortableRequest* portable);

/// Result JSON (SolveRequest, InvalidResult, or a service status) → typed result.
void ResultToIdl(const nlohmann::json& result, const std::string& request_id, const std::string& client_id,
                 const std::string& server_id, double server_time_s, motif_MovementResult* out);
/// Typed result → the result JSON of `motif solve` (same keys, nulls for non-finite numbers).
nlohmann::json ResultFromIdl(const motif_MovementResult& in);

/// "converged", ..., "cancelled", "rejected" ↔ the IDL enumeration.
motif_Status StatusFromName(const std::string& name);
const char* StatusName(motif_Status status);

}  // namespace motif::dds
