#include "model/linked_objects.h"

#include "model/error.h"

#include <algorithm>
#include <cmath>

namespace motif {

int BodyRef::Resolve(const LinkedObjects* links) const {
  if (slot < 0) return body;
  if (!links) throw InputError("linked object L" + std::to_string(slot + 1) + " used without a linked-object table");
  return links->body(slot);
}

std::string BodyRef::ToString(const Model& model) const {
  if (slot >= 0) {
    std::string out = std::to_string(slot + 1);
    out.insert(out.begin(), 'L');  // (operator+ here trips a GCC 12 -Wrestrict false positive)
    return out;
  }
  return body == 0 ? std::string("world") : model.body(body).name;
}

BodyRef ParseBodyRef(const Model& model, const std::string& text) {
  if (text.empty() || text == "world") return BodyRef::World();
  if (text.size() >= 2 && text[0] == 'L' && std::all_of(text.begin() + 1, text.end(), ::isdigit) &&
      model.FindBody(text) < 0) {
    const int k = std::stoi(text.substr(1));
    if (k < 1) throw InputError("linked object '" + text + "': slots count from L1");
    return BodyRef::Linked(k - 1);
  }
  return BodyRef::Of(model.BodyIndex(text));
}

LinkedObjects::LinkedObjects(int slots, double threshold, double hysteresis)
    : binding_(std::max(slots, 0), 0), threshold_(threshold), hysteresis_(hysteresis) {
  if (slots < 0) throw InputError("linked objects: slot count must be >= 0");
  if (!(hysteresis >= 0.0)) throw InputError("linked objects: hysteresis must be >= 0");
}

int LinkedObjects::body(int slot) const {
  if (slot < 0 || slot >= slots())
    throw InputError("linked object L" + std::to_string(slot + 1) + " does not exist (table has " +
                     std::to_string(slots()) + " slots)");
  return binding_[slot];
}

bool LinkedObjects::Update(const Model& model) {
  std::vector<double> s(model.num_bodies(), 0.0);
  for (int i = 0; i < model.num_bodies(); ++i) s[i] = model.body(i).saliency;
  return Update(model, s);
}

bool LinkedObjects::Update(const Model& model, const std::vector<double>& saliency) {
  if (static_cast<int>(saliency.size()) != model.num_bodies())
    throw InputError("linked objects: expected " + std::to_string(model.num_bodies()) + " saliencies, got " +
                     std::to_string(saliency.size()));
  for (double v : saliency)
    if (!std::isfinite(v)) throw InputError("linked objects: saliency must be finite");
  bound_.resize(model.num_bodies(), false);
  // Keep the previous order of known objects; new objects go to the end, then sort.
  std::vector<int> order;
  for (int i : attention_)
    if (i < model.num_bodies() && model.body(i).is_object) order.push_back(i);
  for (int i = 0; i < model.num_bodies(); ++i)
    if (model.body(i).is_object && std::find(order.begin(), order.end(), i) == order.end()) {
      // A newcomer is placed by plain saliency among the others (no hysteresis against it).
      auto pos = std::find_if(order.begin(), order.end(), [&](int o) { return saliency[o] < saliency[i]; });
      order.insert(pos, i);
    }
  // Bubble pass with hysteresis: a lower-ranked object overtakes only by more than h.
  bool swapped = true;
  while (swapped) {
    swapped = false;
    for (std::size_t k = 0; k + 1 < order.size(); ++k)
      if (saliency[order[k + 1]] > saliency[order[k]] + hysteresis_) {
        std::swap(order[k], order[k + 1]);
        swapped = true;
      }
  }
  attention_ = order;
  for (int i : order) {
    if (bound_[i])
      bound_[i] = saliency[i] >= threshold_ - hysteresis_;
    else
      bound_[i] = saliency[i] >= threshold_ + hysteresis_;
  }
  std::vector<int> binding(binding_.size(), 0);
  std::size_t k = 0;
  for (int i : order) {
    if (k >= binding.size()) break;
    if (bound_[i]) binding[k++] = i;
  }
  const bool changed = binding != binding_;
  binding_ = binding;
  return changed;
}

}  // namespace motif
