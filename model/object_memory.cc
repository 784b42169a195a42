#include "model/object_memory.h"

#include "model/error.h"
#include "model/kinematics.h"

#include <Eigen/Geometry>

#include <cmath>

namespace motif {
namespace {

void Check(bool ok, const std::string& what) {
  if (!ok) throw InputError("object memory: " + what);
}

bool FinitePose(const Iso3& X) { return X.matrix().allFinite(); }

}  // namespace

ObjectMemory::ObjectMemory(const Model& model, ObjectMemoryOptions o) : options_(o) {
  Check(o.confidence_gain > 0 && o.confidence_gain <= 1, "confidence_gain must be in (0, 1]");
  Check(o.decay_rate >= 0 && std::isfinite(o.decay_rate), "decay_rate must be a finite number >= 0");
  Check(o.lost_confidence >= 0 && o.lost_confidence < 1, "lost_confidence must be in [0, 1)");
  Check(o.min_filter_gain > 0 && o.min_filter_gain <= 1, "min_filter_gain must be in (0, 1]");
  Check(o.jump_reset > 0 && std::isfinite(o.jump_reset), "jump_reset must be a finite number > 0 (m)");
  Check(o.saliency_decay >= 0 && std::isfinite(o.saliency_decay), "saliency_decay must be a finite number >= 0");
  Check(o.history >= 1 && o.history <= 100000, "history must be in [1, 100000]");
  index_of_body_.assign(model.num_bodies(), -1);
  for (int b = 0; b < model.num_bodies(); ++b) {
    const Body& body = model.body(b);
    if (!body.is_object) continue;
    index_of_body_[b] = static_cast<int>(entries_.size());
    MemoryEntry e;
    e.body = b;
    e.name = body.name;
    e.base_saliency = body.saliency;
    entries_.push_back(std::move(e));
  }
  seen_since_advance_.assign(entries_.size(), 0);
}

int ObjectMemory::Index(int body, const char* what) const {
  if (body < 0 || body >= static_cast<int>(index_of_body_.size()) || index_of_body_[body] < 0)
    throw InputError(std::string("object memory: ") + what + ": body " + std::to_string(body) +
                     " is not a scene object");
  return index_of_body_[body];
}

void ObjectMemory::Observe(int body, double time, const Iso3& pose) {
  const int i = Index(body, "Observe");
  Check(std::isfinite(time) && time >= time_, "Observe: time must be finite and not before the memory's (" +
                                                  std::to_string(time_) + " s)");
  Check(FinitePose(pose), "Observe: the pose of '" + entries_[i].name + "' is not finite");
  if (frozen_) return;
  MemoryEntry& e = entries_[i];
  if (e.carried || e.total_observations == 0 || (pose.translation() - e.pose.translation()).norm() > options_.jump_reset) {
    e.pose = pose;
    e.observations = 1;
  } else {
    ++e.observations;
    const double k = std::max(1.0 / e.observations, options_.min_filter_gain);
    e.pose.translation() += k * (pose.translation() - e.pose.translation());
    const Eigen::Quaterniond qa(e.pose.linear()), qb(pose.linear());
    e.pose.linear() = qa.slerp(k, qb).normalized().toRotationMatrix();
  }
  e.carried = false;
  ++e.total_observations;
  e.confidence += options_.confidence_gain * (1.0 - e.confidence);
  e.last_seen = time;
  e.history.push_back({time, pose});
  while (static_cast<int>(e.history.size()) > options_.history) e.history.pop_front();
  seen_since_advance_[i] = 1;
}

void ObjectMemory::Carry(int body, double time, const Iso3& pose) {
  const int i = Index(body, "Carry");
  Check(std::isfinite(time) && time >= time_, "Carry: time must be finite and not before the memory's");
  Check(FinitePose(pose), "Carry: the pose of '" + entries_[i].name + "' is not finite");
  MemoryEntry& e = entries_[i];
  e.pose = pose;
  e.carried = true;
  e.confidence = 1.0;
  e.observations = 0;
  seen_since_advance_[i] = 1;
}

void ObjectMemory::Advance(double time) {
  Check(std::isfinite(time) && time >= time_, "Advance: time must be finite and not before the memory's (" +
                                                  std::to_string(time_) + " s)");
  const double dt = time - time_;
  time_ = time;
  const double keep = std::exp(-options_.decay_rate * dt);
  const double keep_event = std::exp(-options_.saliency_decay * dt);
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    MemoryEntry& e = entries_[i];
    if (!frozen_ && !seen_since_advance_[i] && !e.carried) e.confidence *= keep;
    e.event_saliency *= keep_event;
    seen_since_advance_[i] = 0;
  }
}

void ObjectMemory::Excite(int body, double amount, double time) {
  const int i = Index(body, "Excite");
  Check(std::isfinite(amount) && amount >= 0, "Excite: the amount must be a finite number >= 0");
  Check(std::isfinite(time) && time >= time_, "Excite: time must be finite and not before the memory's");
  entries_[i].event_saliency += amount;
}

const MemoryEntry& ObjectMemory::entry(int body) const { return entries_[Index(body, "entry")]; }

bool ObjectMemory::lost(int body) const {
  const MemoryEntry& e = entry(body);
  return !e.known() || e.confidence < options_.lost_confidence;
}

double ObjectMemory::saliency(int body) const {
  const MemoryEntry& e = entry(body);
  return e.known() ? e.base_saliency + e.event_saliency : 0.0;
}

std::vector<double> ObjectMemory::Saliency(int num_bodies) const {
  Check(num_bodies == static_cast<int>(index_of_body_.size()),
        "Saliency: the model has " + std::to_string(num_bodies) + " bodies, the memory was built for " +
            std::to_string(index_of_body_.size()));
  std::vector<double> s(num_bodies, 0.0);
  for (const MemoryEntry& e : entries_) s[e.body] = saliency(e.body);
  return s;
}

void ObjectMemory::WriteTo(Model& model, const Data& data) const {
  Check(model.num_bodies() == static_cast<int>(index_of_body_.size()),
        "WriteTo: the model has " + std::to_string(model.num_bodies()) + " bodies, the memory was built for " +
            std::to_string(index_of_body_.size()));
  // Model order puts parents first, so a parent object's new pose is known before its children.
  std::vector<Iso3> X_W(data.X_WB.begin(), data.X_WB.end());
  for (int b = 0; b < model.num_bodies(); ++b) {
    const int parent = model.body(b).parent;
    const int i = index_of_body_[b];
    if (i >= 0 && entries_[i].known() && !entries_[i].carried && (parent <= 0 || model.body(parent).is_object)) {
      Body& body = model.mutable_body(b);
      // Fixed joint of an object: X_W,b = X_W,parent · X_PJ.
      body.joint.X_PJ = (parent < 0 ? Iso3::Identity() : X_W[parent]).inverse() * entries_[i].pose;
      X_W[b] = entries_[i].pose;
    } else if (parent >= 0) {
      X_W[b] = X_W[parent] * (data.X_WB[parent].inverse() * data.X_WB[b]);
    }
  }
}

}  // namespace motif
