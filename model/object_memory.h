#pragma once
/// Persistent object memory (paper §III: the robot knows objects from its camera, not from a
/// simulator): per scene object an estimated pose in the world, a confidence, a short history
/// of observed poses and a saliency for the attention list (model/linked_objects.h).
///
/// - Observe(b, t, X): an observation (e.g. sim/perception.h) of object b at time t.
///   Confidence c ← c + gain·(1 − c). The estimate follows the observations by an exponential
///   filter with gain k = max(1/n, min_filter_gain) (n: observations since the last reset):
///   position p ← p + k (z − p), orientation slerped by k. An observation farther than
///   jump_reset from the estimate (the object was moved) restarts the filter at it.
/// - Advance(t): time passes. The confidence of every object not observed since the previous
///   Advance decays, c ← c·exp(−decay_rate·Δt): an occluded or unseen object keeps its last
///   pose and history; below lost_confidence it is reported lost() but never forgotten. Event
///   saliency (Excite) decays with saliency_decay.
/// - Carry(b, t, X): the pose of an object the robot holds (proprioception through the body
///   schema): the estimate is set, confidence 1, the history gets no entry.
/// - Freeze(true): while the robot walks, object locations are frozen in world coordinates
///   (as the paper does): observations are ignored and confidence does not decay.
/// - Excite(b, amount, t): a tutor shaking or pointing at b raises its event saliency.
///   saliency(b) = the object's base saliency (scene) + its event saliency; an object never
///   observed has saliency 0, so it cannot be bound before the robot has seen it.
///
/// Deterministic; no allocation after construction except the bounded history.
#include "model/model.h"

#include <deque>
#include <limits>
#include <string>
#include <vector>

namespace motif {

struct Data;

struct ObjectMemoryOptions {
  double confidence_gain = 0.3;   ///< per observation, in (0, 1]
  double decay_rate = 0.3;        ///< 1/s while not observed (≥ 0)
  double lost_confidence = 0.05;  ///< below: lost() (the entry stays)
  double min_filter_gain = 0.2;   ///< in (0, 1]: the filter's gain after the first observations
  double jump_reset = 0.05;       ///< m: an observation this far away restarts the filter
  double saliency_decay = 0.2;    ///< 1/s: event saliency decays toward 0
  int history = 32;               ///< observed poses kept per object (≥ 1)
};

struct ObservedPose {
  double time;
  Iso3 pose;
};

struct MemoryEntry {
  int body = -1;
  std::string name;
  Iso3 pose = Iso3::Identity();   ///< estimate in the world (meaningless until known())
  double confidence = 0.0;
  double last_seen = -std::numeric_limits<double>::infinity();
  int observations = 0;           ///< since the filter's last reset
  int total_observations = 0;
  bool carried = false;           ///< last set by Carry (not by an observation)
  double base_saliency = 0.0;     ///< from the scene (Body::saliency)
  double event_saliency = 0.0;    ///< from Excite, decaying
  std::deque<ObservedPose> history;
  bool known() const { return total_observations > 0 || carried; }
};

class ObjectMemory {
 public:
  /// One entry per object body of `model` (Body::is_object), in model order. Throws
  /// InputError for an option out of range (named).
  explicit ObjectMemory(const Model& model, ObjectMemoryOptions options = {});

  const ObjectMemoryOptions& options() const { return options_; }
  double time() const { return time_; }

  /// Throws InputError for a body that is not an object, a non-finite pose or time, or a time
  /// before the memory's.
  void Observe(int body, double time, const Iso3& pose);
  void Carry(int body, double time, const Iso3& pose);
  void Advance(double time);
  void Freeze(bool frozen) { frozen_ = frozen; }
  bool frozen() const { return frozen_; }
  /// amount ≥ 0 (finite).
  void Excite(int body, double amount, double time);

  const std::vector<MemoryEntry>& entries() const { return entries_; }
  /// Throws InputError for a body that is not an object.
  const MemoryEntry& entry(int body) const;
  bool lost(int body) const;
  double saliency(int body) const;
  /// Saliency of every body of the model (0 for robot bodies and unknown objects): the input
  /// of LinkedObjects::Update.
  std::vector<double> Saliency(int num_bodies) const;

  /// Writes the estimates of the known objects that are not carried into the model: their
  /// joint frames (X_PJ) so that, at the configuration of `data` (after ForwardKinematics),
  /// each object's frame lies at its estimated pose. Objects never observed keep their place.
  void WriteTo(Model& model, const Data& data) const;

 private:
  int Index(int body, const char* what) const;
  ObjectMemoryOptions options_;
  std::vector<MemoryEntry> entries_;
  std::vector<int> index_of_body_;  // body → entry (-1: not an object)
  std::vector<char> seen_since_advance_;
  double time_ = 0.0;
  bool frozen_ = false;
};

}  // namespace motif
