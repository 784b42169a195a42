#pragma once
/// Linked objects and attention (paper §IV).
///
/// Task descriptors name bodies through a BodyRef: a concrete body, the world, or a linked
/// object slot L1, L2, ... . A LinkedObjects table binds every slot to a body: L1 to the most
/// salient object, L2 to the next, and so on; a slot whose object is missing or below the
/// saliency threshold points to the world. Tasks resolve their BodyRefs at every evaluation,
/// so they re-bind as soon as the attention order changes.
///
/// Hysteresis (h ≥ 0) keeps the binding stable under sensor noise:
///  - the current order is kept unless an object's saliency exceeds the one ranked above it
///    by more than h;
///  - an unbound object binds when its saliency reaches threshold + h; a bound one unbinds
///    when it falls below threshold − h.
#include "model/model.h"

#include <string>
#include <vector>

namespace motif {

class LinkedObjects;

/// A body named by a task: concrete body index, or linked object slot (0 = L1, 1 = L2, ...).
struct BodyRef {
  int body = 0;   ///< body index when slot < 0 (0 = world)
  int slot = -1;  ///< linked object slot, or -1

  static BodyRef World() { return {0, -1}; }
  static BodyRef Of(int body_index) { return {body_index, -1}; }
  static BodyRef Linked(int slot_index) { return {0, slot_index}; }

  bool is_linked() const { return slot >= 0; }
  /// The body this reference points to now. Linked slots need a table (nullptr throws
  /// InputError naming the slot).
  int Resolve(const LinkedObjects* links) const;
  /// "world", "L1", or the body name.
  std::string ToString(const Model& model) const;
};

/// Parses "world", "L<k>" (k ≥ 1) or a body name of `model`. Throws InputError otherwise.
BodyRef ParseBodyRef(const Model& model, const std::string& text);

class LinkedObjects {
 public:
  /// `slots`: number of linked objects (L1..Ln); `threshold`: minimum saliency to bind;
  /// `hysteresis`: see the header comment.
  LinkedObjects(int slots = 2, double threshold = 0.1, double hysteresis = 0.05);

  /// Re-reads the saliency of every object body of `model` (Body::is_object) and updates
  /// the attention order and the slot bindings. Returns true if any slot changed.
  bool Update(const Model& model);
  /// Same with explicit saliencies, indexed by body (size num_bodies; non-objects ignored).
  bool Update(const Model& model, const std::vector<double>& saliency);

  int slots() const { return static_cast<int>(binding_.size()); }
  /// Body bound to slot k (0 = world).
  int body(int slot) const;
  /// Objects in attention order, most salient first (bound and unbound).
  const std::vector<int>& attention() const { return attention_; }
  double threshold() const { return threshold_; }
  double hysteresis() const { return hysteresis_; }

 private:
  std::vector<int> binding_;
  std::vector<int> attention_;
  std::vector<bool> bound_;  ///< by body index: currently above threshold
  double threshold_, hysteresis_;
};

}  // namespace motif
