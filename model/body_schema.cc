#include "model/body_schema.h"

#include "model/error.h"

#include <optional>

namespace motif {

void Attach(Model& model, const Data& data, int body, int carrier) {
  if (body <= 0 || body >= model.num_bodies())
    throw InputError("attach: body index " + std::to_string(body) + " is not a movable body");
  if (carrier < 0 || carrier >= model.num_bodies())
    throw InputError("attach: carrier index " + std::to_string(carrier) + " out of range");
  if (static_cast<int>(data.X_WB.size()) != model.num_bodies())
    throw InputError("attach: Data was built for another model");
  const Iso3 X_CB = data.X_WB[carrier].inverse() * data.X_WB[body];
  model.Reparent(body, carrier, X_CB);
}

void Detach(Model& model, const Data& data, int body, int support) { Attach(model, data, body, support); }

void Attach(Model& model, const Data& data, const std::string& body, const std::string& carrier) {
  Attach(model, data, model.BodyIndex(body), model.BodyIndex(carrier));
}

void Detach(Model& model, const Data& data, const std::string& body, const std::string& support) {
  Detach(model, data, model.BodyIndex(body), model.BodyIndex(support));
}

bool ChangeBodySchema(Model& model, Data& data, std::span<const BodySchemaChange> changes, CollisionModel* cmodel,
                      LinkedObjects* links) {
  if (static_cast<int>(data.X_WB.size()) != model.num_bodies() || data.q.size() != model.nq())
    throw InputError("body schema: Data was built for another model");
  Model next = model;
  Data next_data = data;
  ForwardKinematics(next, next_data, data.q);
  for (const BodySchemaChange& c : changes) {
    Attach(next, next_data, c.body, c.parent);
    ForwardKinematics(next, next_data, data.q);
  }
  std::optional<CollisionModel> next_cmodel;
  if (cmodel) {
    next_cmodel.emplace(*cmodel);
    next_cmodel->UpdatePairs(next, data.q);
  }
  bool rebound = false;
  if (links) {
    LinkedObjects next_links = *links;
    rebound = next_links.Update(next);
    *links = std::move(next_links);
  }
  model = std::move(next);
  data = std::move(next_data);
  if (cmodel) *cmodel = std::move(*next_cmodel);
  return rebound;
}

std::vector<std::unique_ptr<Task>> HoldGraspTasks(const Model& model, const Data& data, int hand, int object,
                                                  std::vector<Eigen::VectorXd>* targets) {
  std::vector<std::unique_ptr<Task>> tasks;
  const std::string base = model.body(hand).name + "_on_" + model.body(object).name;
  tasks.push_back(std::make_unique<PositionTask>(base + "_position", BodyRef::Of(hand), BodyRef::Of(object),
                                                 BodyRef::Of(object)));
  tasks.push_back(std::make_unique<EulerTask>(base + "_orientation", BodyRef::Of(hand), BodyRef::Of(object)));
  if (targets) {
    targets->clear();
    for (const auto& t : tasks) {
      Eigen::VectorXd x(t->dim());
      t->Value(model, data, nullptr, x);
      targets->push_back(x);
    }
  }
  return tasks;
}

}  // namespace motif
