#include "service/dds/dds.h"

namespace motif::dds {

dds_return_t Check(dds_return_t rc, const char* what) {
  if (rc < 0) throw DdsError(std::string(what) + ": " + dds_strretcode(rc));
  return rc;
}

void SetQos(TopicKind kind, dds_qos_t* q, int result_cache) {
  (void)result_cache;
  switch (kind) {
    case TopicKind::kRequest:
    case TopicKind::kCancel:
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
      dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
      break;
    case TopicKind::kResult:
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
      dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
      break;
    case TopicKind::kProgress:
      dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
      dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
      break;
    case TopicKind::kStatus:
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
      dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
      dds_qset_liveliness(q, DDS_LIVELINESS_AUTOMATIC, static_cast<dds_duration_t>(kServerLease * 1e9));
      break;
  }
}

Domain::Domain(int domain) {
  participant = Entity(Check(dds_create_participant(static_cast<dds_domainid_t>(domain), nullptr, nullptr),
                             "dds_create_participant"));
  auto topic = [&](const dds_topic_descriptor_t* desc, const char* name, TopicKind kind) {
    Qos q;
    SetQos(kind, q.get());
    // Topics are children of the participant; deleting it deletes them.
    return Entity(Check(dds_create_topic(participant.get(), desc, name, q.get(), nullptr), "dds_create_topic"));
  };
  request = topic(&motif_MovementRequest_desc, kRequestTopic, TopicKind::kRequest);
  result = topic(&motif_MovementResult_desc, kResultTopic, TopicKind::kResult);
  progress = topic(&motif_Progress_desc, kProgressTopic, TopicKind::kProgress);
  cancel = topic(&motif_Cancel_desc, kCancelTopic, TopicKind::kCancel);
  status = topic(&motif_ServerStatus_desc, kStatusTopic, TopicKind::kStatus);
}

dds_entity_t Domain::Topic(TopicKind kind) const {
  switch (kind) {
    case TopicKind::kRequest: return request.get();
    case TopicKind::kResult: return result.get();
    case TopicKind::kProgress: return progress.get();
    case TopicKind::kCancel: return cancel.get();
    case TopicKind::kStatus: return status.get();
  }
  return 0;
}

Entity Domain::Reader(TopicKind kind, dds_listener_t* listener, int result_cache) const {
  Qos q;
  SetQos(kind, q.get(), result_cache);
  return Entity(Check(dds_create_reader(participant.get(), Topic(kind), q.get(), listener), "dds_create_reader"));
}

Entity Domain::Writer(TopicKind kind, int result_cache) const {
  Qos q;
  SetQos(kind, q.get(), result_cache);
  // Keep the participant's own unregistered instances from lingering: the writer disposes
  // nothing automatically (a server that exits takes its results with it).
  dds_qset_writer_data_lifecycle(q.get(), false);
  return Entity(Check(dds_create_writer(participant.get(), Topic(kind), q.get(), nullptr), "dds_create_writer"));
}

Loan::Loan(dds_entity_t reader, int max, bool take) : reader_(reader) {
  if (max > kMax) max = kMax;
  const dds_return_t n = take ? dds_take(reader, samples_, infos_, static_cast<size_t>(max), static_cast<uint32_t>(max))
                              : dds_read(reader, samples_, infos_, static_cast<size_t>(max), static_cast<uint32_t>(max));
  n_ = n > 0 ? n : 0;
}

Loan::~Loan() {
  if (n_ > 0) dds_return_loan(reader_, samples_, n_);
}

}  // namespace motif::dds
