#pragma once
// Small RAII types over Cyclone DDS's C API (Debian ships no C++ binding): a participant, typed
// writers and readers of the topics of topics.hpp, a waitset with a wake-up, and helpers for the
// IDL's bounded strings and sequences. Used by server/ and sim/, the only places DDS may appear.
//
// Entities are move-only and deleted in their destructors. Cyclone deletes an entity's children
// with it, so deleting a Writer or Reader after its Participant is harmless (the second delete
// returns an error that is ignored); deleting them before is the usual order.

#include <dds/dds.h>

#include <chrono>
#include <cstdint>
#include <cstring>
#include <map>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "wardfleet/proto/topics.hpp"

namespace wardfleet::proto {

/// Throws std::runtime_error("<what>: <dds_strretcode(rc)>") when rc < 0; returns rc otherwise.
dds_entity_t CheckDds(dds_return_t rc, std::string_view what);

/// A domain participant. Owns the topics its writers and readers use (one per topic, created on
/// first use) and, when it was given a configuration, the domain itself.
class Participant {
 public:
  /// A participant on `domain_id` with the process's configuration (CYCLONEDDS_URI, else
  /// Cyclone's defaults). Throws std::runtime_error with dds_strretcode on failure.
  explicit Participant(uint32_t domain_id);
  /// The same, but first creates the domain with the XML configuration `config` (e.g.
  /// LoopbackConfig()) instead of CYCLONEDDS_URI; it must be the first participant of that domain
  /// in this process (Cyclone refuses to create a domain twice: std::runtime_error).
  Participant(uint32_t domain_id, const std::string& config);
  ~Participant();
  Participant(Participant&& other) noexcept;
  Participant& operator=(Participant&& other) noexcept;
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  dds_entity_t entity() const { return participant_; }
  uint32_t domain_id() const { return domain_id_; }
  /// The topic entity for `topic` (its name, type and QoS from topics.hpp), created on first use.
  dds_entity_t TopicEntity(Topic topic);

 private:
  void Release() noexcept;

  uint32_t domain_id_ = 0;
  dds_entity_t domain_ = 0;  // 0 unless this object created the domain
  dds_entity_t participant_ = 0;
  std::map<Topic, dds_entity_t> topics_;
};

namespace detail {
/// Throws std::invalid_argument unless `Msg` is the type of `topic` (by size; the types are C
/// structs of distinct layouts).
void CheckType(Topic topic, std::size_t msg_size, std::string_view msg_name);
dds_entity_t CreateWriter(Participant& participant, Topic topic);
dds_entity_t CreateReader(Participant& participant, Topic topic);
/// Deletes the entity if it is not 0; ignores errors (it may be gone with its parent).
void DeleteEntity(dds_entity_t entity) noexcept;
}  // namespace detail

/// Base of Writer and Reader: owns one entity.
class Entity {
 public:
  Entity() = default;
  explicit Entity(dds_entity_t entity) : entity_(entity) {}
  ~Entity() { detail::DeleteEntity(entity_); }
  Entity(Entity&& other) noexcept : entity_(std::exchange(other.entity_, 0)) {}
  Entity& operator=(Entity&& other) noexcept {
    if (this != &other) {
      detail::DeleteEntity(entity_);
      entity_ = std::exchange(other.entity_, 0);
    }
    return *this;
  }
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;

  dds_entity_t entity() const { return entity_; }

 private:
  dds_entity_t entity_ = 0;
};

/// A writer of `topic`, whose type must be Msg (wardfleet_msg_*), with the topic's QoS.
template <class Msg>
class Writer : public Entity {
 public:
  /// Throws std::invalid_argument if Msg is not the topic's type, std::runtime_error if Cyclone
  /// fails.
  Writer(Participant& participant, Topic topic)
      : Entity((detail::CheckType(topic, sizeof(Msg), "Writer"),
                detail::CreateWriter(participant, topic))),
        topic_(topic) {}

  Topic topic() const { return topic_; }
  /// Publishes `sample`; false when Cyclone refuses (the return code is not kept: a writer's
  /// failures are a bad sample or a deleted entity, both bugs the caller logs).
  bool Write(const Msg& sample) { return dds_write(entity(), &sample) == DDS_RETCODE_OK; }
  /// Disposes the instance whose key `key_sample` carries (readers see it not alive).
  bool Dispose(const Msg& key_sample) {
    return dds_dispose(entity(), &key_sample) == DDS_RETCODE_OK;
  }
  /// Unregisters the instance whose key `key_sample` carries (this writer stops updating it).
  bool Unregister(const Msg& key_sample) {
    return dds_unregister_instance(entity(), &key_sample) == DDS_RETCODE_OK;
  }
  /// How many readers this writer is matched with now.
  uint32_t MatchedReaders() const {
    dds_publication_matched_status_t status{};
    return dds_get_publication_matched_status(entity(), &status) == DDS_RETCODE_OK
               ? status.current_count
               : 0;
  }

 private:
  Topic topic_;
};

/// A reader of `topic`, whose type must be Msg (wardfleet_msg_*), with the topic's QoS.
template <class Msg>
class Reader : public Entity {
 public:
  /// Throws std::invalid_argument if Msg is not the topic's type, std::runtime_error if Cyclone
  /// fails.
  Reader(Participant& participant, Topic topic)
      : Entity((detail::CheckType(topic, sizeof(Msg), "Reader"),
                detail::CreateReader(participant, topic))),
        topic_(topic),
        condition_(CheckDds(dds_create_readcondition(entity(), DDS_ANY_STATE),
                            "dds_create_readcondition")) {}

  Topic topic() const { return topic_; }
  /// A read condition that is triggered while the reader holds any sample (attach it to a
  /// WaitSet; Take empties the reader, which resets it). Owned by the reader.
  dds_entity_t ReadCondition() const { return condition_; }

  /// Takes everything the reader holds, in batches of kBatch loaned samples, until it is empty,
  /// and calls f(const Msg&, const dds_sample_info_t&) for each sample with valid data (a sample
  /// may carry only a key: a dispose or an unregistration; those are taken and skipped). The
  /// sample is a loan: copy what must outlive the call. Returns the number of samples f saw.
  /// Throws std::runtime_error if dds_take fails.
  template <class F>
  int Take(F&& f) {
    int seen = 0;
    for (;;) {
      void* samples[kBatch] = {};
      dds_sample_info_t infos[kBatch];
      const dds_return_t n = dds_take(entity(), samples, infos, kBatch, kBatch);
      CheckDds(n, "dds_take");
      if (n == 0) return seen;
      struct Loan {  // returned even when f throws
        dds_entity_t reader;
        void** samples;
        int32_t n;
        ~Loan() { dds_return_loan(reader, samples, n); }
      } loan{entity(), samples, n};
      for (int i = 0; i < n; ++i) {
        if (!infos[i].valid_data) continue;
        f(*static_cast<const Msg*>(samples[i]), infos[i]);
        ++seen;
      }
    }
  }

  /// How many writers this reader is matched with now.
  uint32_t MatchedWriters() const {
    dds_subscription_matched_status_t status{};
    return dds_get_subscription_matched_status(entity(), &status) == DDS_RETCODE_OK
               ? status.current_count
               : 0;
  }

  static constexpr int kBatch = 16;

 private:
  Topic topic_;
  dds_entity_t condition_ = 0;  // a child of the reader: deleted with it
};

/// A waitset: attach conditions (a Reader's ReadCondition(), or an entity whose status mask is
/// set) with a token each; Wait returns the tokens of those that triggered. Wake(), from any
/// thread, makes a Wait (current or next) return with kWakeToken among its tokens.
class WaitSet {
 public:
  static constexpr intptr_t kWakeToken = -1;

  /// Throws std::runtime_error if Cyclone fails.
  explicit WaitSet(Participant& participant);
  ~WaitSet();
  WaitSet(WaitSet&& other) noexcept;
  WaitSet& operator=(WaitSet&& other) noexcept;
  WaitSet(const WaitSet&) = delete;
  WaitSet& operator=(const WaitSet&) = delete;

  dds_entity_t entity() const { return waitset_; }
  /// Attaches `condition` with `token` (any value but kWakeToken). Throws std::invalid_argument
  /// for kWakeToken, std::runtime_error if Cyclone refuses.
  void Attach(dds_entity_t condition, intptr_t token);
  /// Detaches `condition`; throws std::runtime_error if it is not attached.
  void Detach(dds_entity_t condition);
  /// Blocks until an attached condition triggers, Wake() is called or `timeout` passes; returns
  /// the triggered tokens (empty on timeout). A wake-up is consumed by the Wait that reports it.
  std::vector<intptr_t> Wait(std::chrono::nanoseconds timeout);
  /// Makes Wait return. Thread-safe (for shutdown from another thread).
  void Wake();

 private:
  void Release() noexcept;

  dds_entity_t waitset_ = 0;
  dds_entity_t guard_ = 0;
  std::size_t attached_ = 0;
};

/// The length of the IDL's bounded ids (string<kMaxIdLength>), whose C type is char[65].
inline constexpr std::size_t kMaxIdLength = 64;

/// Copies `id` into `dst`, NUL-terminated and the rest zeroed. Throws std::invalid_argument naming
/// the id if it is longer than 64 characters or contains a NUL.
void SetId(char (&dst)[kMaxIdLength + 1], std::string_view id);
/// The id held in `src` (up to its first NUL, at most 64 characters).
std::string_view IdView(const char (&src)[kMaxIdLength + 1]);

/// Makes `seq` (an idlc dds_sequence_* of flat elements T) hold a copy of `values` in a buffer
/// from dds_alloc, freeing a buffer it owned before. The sample holding `seq` then owns memory:
/// free it with dds_sample_free(&sample, descriptor, DDS_FREE_CONTENTS), which Sample<Msg> does.
template <class Seq, class T>
void AssignSequence(Seq& seq, std::span<const T> values) {
  static_assert(std::is_same_v<std::remove_cvref_t<decltype(*seq._buffer)>, T>,
                "the sequence's element type is not T");
  static_assert(std::is_trivially_copyable_v<T>, "only sequences of flat structs");
  if (seq._release && seq._buffer != nullptr) dds_free(seq._buffer);
  seq._buffer = nullptr;
  seq._length = seq._maximum = 0;
  seq._release = false;
  if (values.empty()) return;
  seq._buffer = static_cast<T*>(dds_alloc(sizeof(T) * values.size()));
  std::memcpy(seq._buffer, values.data(), sizeof(T) * values.size());
  seq._length = seq._maximum = static_cast<uint32_t>(values.size());
  seq._release = true;
}

/// A zero-initialised sample of topic's type Msg that frees what it owns (the buffers of its
/// sequences, see AssignSequence) when it goes: dds_sample_free(..., DDS_FREE_CONTENTS).
template <class Msg>
class Sample {
 public:
  /// Throws std::invalid_argument if Msg is not the topic's type.
  explicit Sample(Topic topic)
      : descriptor_((detail::CheckType(topic, sizeof(Msg), "Sample"), Spec(topic).descriptor)) {}
  ~Sample() { dds_sample_free(&msg_, descriptor_, DDS_FREE_CONTENTS); }
  Sample(const Sample&) = delete;
  Sample& operator=(const Sample&) = delete;

  Msg& operator*() { return msg_; }
  const Msg& operator*() const { return msg_; }
  Msg* operator->() { return &msg_; }
  const Msg* operator->() const { return &msg_; }

 private:
  const dds_topic_descriptor_t* descriptor_;
  Msg msg_{};
};

/// A Cyclone DDS configuration (XML) under which participants on this machine find each other
/// over the loopback interface only, without multicast: interface lo, AllowMulticast false,
/// unicast discovery to the peer localhost, ParticipantIndex auto with MaxAutoParticipantIndex
/// raised to `max_participants` - 1 (one index per process, i.e. per domain instance: at most
/// `max_participants` processes can run on the domain at once; Cyclone's default is 10). With
/// `xmit_lossiness_per_mille` > 0, each instance drops that fraction of the packets it sends
/// (Internal/Test/XmitLossiness), for fault tests. `external_domain_id`, when given, is
/// Discovery/ExternalDomainId: two domains of one process with the same external id talk over
/// the network as if they were one (how a test gets two "processes" in one).
///
/// How a process uses it: either setenv("CYCLONEDDS_URI", LoopbackConfig(n).c_str(), 1) before
/// its first participant is created (Cyclone reads the variable when it creates a domain), or pass
/// it to Participant(domain_id, config). Throws std::invalid_argument for max_participants
/// outside [1, 120] or lossiness outside [0, 1000].
std::string LoopbackConfig(int max_participants, int xmit_lossiness_per_mille = 0,
                           std::optional<uint32_t> external_domain_id = std::nullopt);

}  // namespace wardfleet::proto
