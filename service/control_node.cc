#include "service/control_node.h"

#include "control.h"  // generated from idl/control.idl
#include "service/dds/dds.h"

#include <cmath>
#include <vector>

namespace motif::dds {
namespace {

using nlohmann::json;

std::string Field(const json& e, const char* k) { return e.contains(k) && e[k].is_string() ? e[k].get<std::string>() : ""; }

}  // namespace

struct ControlPublisher::Impl {
  std::string id;
  Entity participant, t_state, t_objects, t_node, t_event;
  Entity w_state, w_objects, w_node, w_event;
  std::string last_node;
  unsigned long long seq = 0;
  std::vector<std::string> joint_names;
  std::vector<char*> joint_ptrs;
};

ControlPublisher::ControlPublisher(int domain, std::string controller_id) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.id = std::move(controller_id);
  m.participant = Entity(Check(dds_create_participant(static_cast<dds_domainid_t>(domain), nullptr, nullptr),
                               "dds_create_participant"));
  auto make = [&](const dds_topic_descriptor_t* desc, const char* name, bool reliable, bool durable, int depth,
                  Entity& topic, Entity& writer) {
    Qos q;
    if (reliable)
      dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    else
      dds_qset_reliability(q.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
    dds_qset_durability(q.get(), durable ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
    dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, depth);
    topic = Entity(Check(dds_create_topic(m.participant.get(), desc, name, q.get(), nullptr), "dds_create_topic"));
    writer = Entity(Check(dds_create_writer(m.participant.get(), topic.get(), q.get(), nullptr), "dds_create_writer"));
  };
  make(&motif_RobotState_desc, "motif_RobotState", false, false, 1, m.t_state, m.w_state);
  make(&motif_ObjectStates_desc, "motif_ObjectStates", false, false, 1, m.t_objects, m.w_objects);
  make(&motif_ActiveNode_desc, "motif_ActiveNode", true, true, 1, m.t_node, m.w_node);
  // Events keyed by the controller: keep the last 256 of its instance.
  make(&motif_ControlEvent_desc, "motif_ControlEvent", true, true, 256, m.t_event, m.w_event);
}

ControlPublisher::~ControlPublisher() = default;

const std::string& ControlPublisher::id() const { return impl_->id; }
long long ControlPublisher::events_written() const { return static_cast<long long>(impl_->seq); }

void ControlPublisher::Step(const StepInfo& s) {
  Impl& m = *impl_;
  const Model& model = *s.model;
  if (m.joint_names.empty()) {
    for (int i = 0; i < model.nq(); ++i) m.joint_names.push_back(model.coordinate(i).name);
    for (std::string& n : m.joint_names) m.joint_ptrs.push_back(n.data());
  }
  std::vector<double> q(s.q->data(), s.q->data() + s.q->size()), qd(s.qdot->data(), s.qdot->data() + s.qdot->size());
  motif_RobotState rs{};
  rs.controller_id = m.id.data();
  rs.t = s.t;
  std::string node = s.node;
  rs.node = node.data();
  rs.joints._length = rs.joints._maximum = static_cast<uint32_t>(m.joint_ptrs.size());
  rs.joints._buffer = m.joint_ptrs.data();
  rs.q._length = rs.q._maximum = static_cast<uint32_t>(q.size());
  rs.q._buffer = q.data();
  rs.qdot._length = rs.qdot._maximum = static_cast<uint32_t>(qd.size());
  rs.qdot._buffer = qd.data();
  dds_write(m.w_state.get(), &rs);

  std::vector<motif_ObjectPose> poses;
  std::vector<std::string> names;
  for (int b : s.world->objects()) names.push_back(model.body(b).name);
  std::size_t k = 0;
  for (int b : s.world->objects()) {
    const Iso3 X = s.world->BodyPose(b);
    const Eigen::Quaterniond qu(X.linear());
    motif_ObjectPose p{};
    p.name = names[k++].data();
    for (int i = 0; i < 3; ++i) p.xyz[i] = X.translation()[i];
    p.quat[0] = qu.w(), p.quat[1] = qu.x(), p.quat[2] = qu.y(), p.quat[3] = qu.z();
    p.grasped = s.world->IsGrasped(b);
    poses.push_back(p);
  }
  motif_ObjectStates os{};
  os.controller_id = m.id.data();
  os.t = s.t;
  os.objects._length = os.objects._maximum = static_cast<uint32_t>(poses.size());
  os.objects._buffer = poses.data();
  dds_write(m.w_objects.get(), &os);
}

void ControlPublisher::Event(const json& e) {
  Impl& m = *impl_;
  const std::string type = Field(e, "type");
  std::string node = Field(e, "node"), object = Field(e, "object"), hand = Field(e, "hand"), why = Field(e, "why"),
              source = Field(e, "source"), parent, primitive;
  if (type.rfind("contact", 0) == 0) object = Field(e, "a"), hand = Field(e, "b");
  if (type == "outcome" || (type == "prediction" && e.contains("critical") && e["critical"].is_string()))
    why = type == "outcome" ? Field(e, "message") : e["critical"].get<std::string>();
  motif_ControlEvent ev{};
  ev.controller_id = m.id.data();
  ev.seq = m.seq++;
  ev.t = e.contains("t") && e["t"].is_number() ? e["t"].get<double>() : 0.0;
  std::string t = type;
  ev.type = t.data();
  ev.node = node.data();
  ev.object = object.data();
  ev.hand = hand.data();
  ev.why = why.data();
  ev.source = source.data();
  ev.critical = type == "prediction" && e.contains("critical") && e["critical"].is_string();
  ev.value = NAN;
  if (type == "prediction" && e.contains("mean_min_clearance_m") && e["mean_min_clearance_m"].is_number())
    ev.value = e["mean_min_clearance_m"].get<double>();
  if (type == "holding_ended" && e.contains("stall_s")) ev.value = e["stall_s"].get<double>();
  dds_write(m.w_event.get(), &ev);
  if (type == "entered") {
    motif_ActiveNode an{};
    an.controller_id = m.id.data();
    an.t = ev.t;
    an.node = node.data();
    an.parent = parent.data();
    an.primitive = primitive.data();
    if (e.contains("parent")) parent = Field(e, "parent"), an.parent = parent.data();
    if (e.contains("primitive")) primitive = Field(e, "primitive"), an.primitive = primitive.data();
    dds_write(m.w_node.get(), &an);
  }
}

}  // namespace motif::dds
