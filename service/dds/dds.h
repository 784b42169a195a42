#pragma once
/// The one thin RAII layer over Cyclone DDS's C API (dds_entity_t) used by the service.
///
/// An Entity owns a dds_entity_t and deletes it (and its children) when destroyed. Every
/// call that returns a negative code throws DdsError naming the call and Cyclone's message.
/// The QoS of each topic of idl/motif.idl is made here, in one place (idl/QOS.md).
#include "motif.h"  // generated from idl/motif.idl

#include <dds/dds.h>

#include <stdexcept>
#include <string>

namespace motif::dds {

struct DdsError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Throws DdsError "`what`: <Cyclone's message>" when rc < 0; returns rc otherwise.
dds_return_t Check(dds_return_t rc, const char* what);

class Entity {
 public:
  Entity() = default;
  explicit Entity(dds_entity_t e) : e_(e) {}
  Entity(Entity&& o) noexcept : e_(o.e_) { o.e_ = 0; }
  Entity& operator=(Entity&& o) noexcept {
    if (this != &o) {
      Reset();
      e_ = o.e_;
      o.e_ = 0;
    }
    return *this;
  }
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  ~Entity() { Reset(); }
  dds_entity_t get() const { return e_; }
  explicit operator bool() const { return e_ > 0; }
  void Reset() {
    if (e_ > 0) dds_delete(e_);
    e_ = 0;
  }

 private:
  dds_entity_t e_ = 0;
};

class Qos {
 public:
  Qos() : q_(dds_create_qos()) {}
  ~Qos() { dds_delete_qos(q_); }
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;
  dds_qos_t* get() const { return q_; }

 private:
  dds_qos_t* q_;
};

/// Topic names (DDS topic = type name without the module).
inline constexpr const char* kRequestTopic = "motif_MovementRequest";
inline constexpr const char* kResultTopic = "motif_MovementResult";
inline constexpr const char* kProgressTopic = "motif_Progress";
inline constexpr const char* kCancelTopic = "motif_Cancel";
inline constexpr const char* kStatusTopic = "motif_ServerStatus";

/// Server liveliness lease (s): a client treats a server as gone after this long without it.
inline constexpr double kServerLease = 1.0;

enum class TopicKind { kRequest, kResult, kProgress, kCancel, kStatus };
/// The QoS of a topic's readers and writers (see idl/QOS.md). `result_cache` bounds the
/// result writer's history (instances kept for late joiners).
void SetQos(TopicKind kind, dds_qos_t* qos, int result_cache = 256);

/// A participant on `domain` and the five topics of the service.
struct Domain {
  explicit Domain(int domain);
  Entity participant;
  Entity request, result, progress, cancel, status;
  dds_entity_t Topic(TopicKind kind) const;
  /// A reader / writer on the topic with its QoS; `listener` may be null.
  Entity Reader(TopicKind kind, dds_listener_t* listener = nullptr, int result_cache = 256) const;
  Entity Writer(TopicKind kind, int result_cache = 256) const;
};

/// C-string helpers for the generated types: a sample owns nothing we allocate here;
/// `Str` returns "" for null.
inline std::string Str(const char* s) { return s ? std::string(s) : std::string(); }

/// A loan of up to `max` samples taken from a reader, returned on destruction.
class Loan {
 public:
  Loan(dds_entity_t reader, int max, bool take = true);
  ~Loan();
  Loan(const Loan&) = delete;
  Loan& operator=(const Loan&) = delete;
  int size() const { return n_; }
  bool valid(int i) const { return infos_[i].valid_data; }
  const dds_sample_info_t& info(int i) const { return infos_[i]; }
  template <class T>
  const T& at(int i) const {
    return *static_cast<const T*>(samples_[i]);
  }

 private:
  static constexpr int kMax = 64;
  dds_entity_t reader_;
  void* samples_[kMax] = {};
  dds_sample_info_t infos_[kMax];
  int n_ = 0;
};

}  // namespace motif::dds
