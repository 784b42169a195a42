#pragma once
/// The controller node's DDS publications (`motif control`, and `motif experiment` when it
/// publishes): typed messages of idl/control.idl on the topics motif_RobotState,
/// motif_ObjectStates (every control step), motif_ActiveNode (on every change of the active
/// leaf) and motif_ControlEvent (every chart event, service/execute.h), each keyed by the
/// controller id. QoS: idl/QOS.md ("Controller node"): state topics best effort, volatile,
/// keep last 1; active node reliable, transient-local, keep last 1; events reliable,
/// transient-local, keep last 256.
#include "service/execute.h"

#include <nlohmann/json.hpp>

#include <memory>
#include <string>

namespace motif::dds {

class ControlPublisher {
 public:
  ControlPublisher(int domain, std::string controller_id);
  ~ControlPublisher();
  ControlPublisher(const ControlPublisher&) = delete;
  ControlPublisher& operator=(const ControlPublisher&) = delete;

  /// RobotState and ObjectStates of this step; ActiveNode when the leaf changed.
  void Step(const StepInfo& step);
  /// One ControlEvent from a chart event's JSON.
  void Event(const nlohmann::json& event);
  const std::string& id() const;
  long long events_written() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace motif::dds
