#include "wardfleet/proto/dds.hpp"

#include <string>

namespace wardfleet::proto {

dds_entity_t CheckDds(dds_return_t rc, std::string_view what) {
  if (rc < 0) throw std::runtime_error(std::string(what) + ": " + dds_strretcode(rc));
  return rc;
}

namespace detail {

void CheckType(Topic topic, std::size_t msg_size, std::string_view msg_name) {
  const TopicSpec& spec = Spec(topic);
  if (spec.descriptor->m_size != msg_size) {
    throw std::invalid_argument(std::string(msg_name) + " of " + spec.name +
                                ": the message type (" + std::to_string(msg_size) +
                                " bytes) is not the topic's " + spec.descriptor->m_typename + " (" +
                                std::to_string(spec.descriptor->m_size) + " bytes)");
  }
}

dds_entity_t CreateWriter(Participant& participant, Topic topic) {
  const Qos qos = MakeQos(topic);
  return CheckDds(
      dds_create_writer(participant.entity(), participant.TopicEntity(topic), qos.get(), nullptr),
      std::string("dds_create_writer ") + Spec(topic).name);
}

dds_entity_t CreateReader(Participant& participant, Topic topic) {
  const Qos qos = MakeQos(topic);
  return CheckDds(
      dds_create_reader(participant.entity(), participant.TopicEntity(topic), qos.get(), nullptr),
      std::string("dds_create_reader ") + Spec(topic).name);
}

void DeleteEntity(dds_entity_t entity) noexcept {
  if (entity > 0) dds_delete(entity);
}

}  // namespace detail

Participant::Participant(uint32_t domain_id) : domain_id_(domain_id) {
  participant_ = CheckDds(dds_create_participant(domain_id, nullptr, nullptr),
                          "dds_create_participant on domain " + std::to_string(domain_id));
}

Participant::Participant(uint32_t domain_id, const std::string& config) : domain_id_(domain_id) {
  domain_ = CheckDds(dds_create_domain(domain_id, config.c_str()),
                     "dds_create_domain " + std::to_string(domain_id));
  const dds_entity_t participant = dds_create_participant(domain_id, nullptr, nullptr);
  if (participant < 0) {
    detail::DeleteEntity(domain_);
    CheckDds(participant, "dds_create_participant on domain " + std::to_string(domain_id));
  }
  participant_ = participant;
}

Participant::~Participant() { Release(); }

Participant::Participant(Participant&& other) noexcept
    : domain_id_(other.domain_id_),
      domain_(std::exchange(other.domain_, 0)),
      participant_(std::exchange(other.participant_, 0)),
      topics_(std::move(other.topics_)) {
  other.topics_.clear();
}

Participant& Participant::operator=(Participant&& other) noexcept {
  if (this != &other) {
    Release();
    domain_id_ = other.domain_id_;
    domain_ = std::exchange(other.domain_, 0);
    participant_ = std::exchange(other.participant_, 0);
    topics_ = std::move(other.topics_);
    other.topics_.clear();
  }
  return *this;
}

void Participant::Release() noexcept {
  // Deleting the participant deletes its topics, readers, writers, waitsets and conditions.
  detail::DeleteEntity(participant_);
  detail::DeleteEntity(domain_);
  participant_ = domain_ = 0;
  topics_.clear();
}

dds_entity_t Participant::TopicEntity(Topic topic) {
  if (const auto it = topics_.find(topic); it != topics_.end()) return it->second;
  const TopicSpec& spec = Spec(topic);
  const Qos qos = MakeQos(topic);
  const dds_entity_t entity =
      CheckDds(dds_create_topic(participant_, spec.descriptor, spec.name, qos.get(), nullptr),
               std::string("dds_create_topic ") + spec.name);
  topics_.emplace(topic, entity);
  return entity;
}

WaitSet::WaitSet(Participant& participant) {
  waitset_ = CheckDds(dds_create_waitset(participant.entity()), "dds_create_waitset");
  const dds_entity_t guard = dds_create_guardcondition(participant.entity());
  const dds_return_t attached = guard < 0 ? guard : dds_waitset_attach(waitset_, guard, kWakeToken);
  if (attached < 0) {
    detail::DeleteEntity(guard);
    detail::DeleteEntity(waitset_);
    CheckDds(attached, "WaitSet guard condition");
  }
  guard_ = guard;
  attached_ = 1;
}

WaitSet::~WaitSet() { Release(); }

WaitSet::WaitSet(WaitSet&& other) noexcept
    : waitset_(std::exchange(other.waitset_, 0)),
      guard_(std::exchange(other.guard_, 0)),
      attached_(std::exchange(other.attached_, 0)) {}

WaitSet& WaitSet::operator=(WaitSet&& other) noexcept {
  if (this != &other) {
    Release();
    waitset_ = std::exchange(other.waitset_, 0);
    guard_ = std::exchange(other.guard_, 0);
    attached_ = std::exchange(other.attached_, 0);
  }
  return *this;
}

void WaitSet::Release() noexcept {
  detail::DeleteEntity(waitset_);
  detail::DeleteEntity(guard_);
  waitset_ = guard_ = 0;
  attached_ = 0;
}

void WaitSet::Attach(dds_entity_t condition, intptr_t token) {
  if (token == kWakeToken) {
    throw std::invalid_argument("WaitSet::Attach: token " + std::to_string(token) +
                                " is kWakeToken, reserved for Wake()");
  }
  CheckDds(dds_waitset_attach(waitset_, condition, token),
           "dds_waitset_attach of entity " + std::to_string(condition));
  ++attached_;
}

void WaitSet::Detach(dds_entity_t condition) {
  CheckDds(dds_waitset_detach(waitset_, condition),
           "dds_waitset_detach of entity " + std::to_string(condition));
  --attached_;
}

std::vector<intptr_t> WaitSet::Wait(std::chrono::nanoseconds timeout) {
  std::vector<dds_attach_t> triggered(attached_);
  const dds_return_t n =
      CheckDds(dds_waitset_wait(waitset_, triggered.data(), triggered.size(), timeout.count()),
               "dds_waitset_wait");
  std::vector<intptr_t> tokens;
  for (dds_return_t i = 0; i < n && static_cast<std::size_t>(i) < triggered.size(); ++i) {
    const auto token = static_cast<intptr_t>(triggered[static_cast<std::size_t>(i)]);
    if (token == kWakeToken) {
      bool was_set = false;
      dds_take_guardcondition(guard_, &was_set);
    }
    tokens.push_back(token);
  }
  return tokens;
}

void WaitSet::Wake() { dds_set_guardcondition(guard_, true); }

void SetId(char (&dst)[kMaxIdLength + 1], std::string_view id) {
  if (id.size() > kMaxIdLength) {
    throw std::invalid_argument("id '" + std::string(id) + "' is " + std::to_string(id.size()) +
                                " characters long, more than " + std::to_string(kMaxIdLength));
  }
  if (id.find('\0') != std::string_view::npos) {
    throw std::invalid_argument("id '" + std::string(id.substr(0, id.find('\0'))) +
                                "...' contains a NUL character");
  }
  std::memset(dst, 0, sizeof dst);
  std::memcpy(dst, id.data(), id.size());
}

std::string_view IdView(const char (&src)[kMaxIdLength + 1]) {
  return std::string_view(src, strnlen(src, kMaxIdLength));
}

std::string LoopbackConfig(int max_participants, int xmit_lossiness_per_mille,
                           std::optional<uint32_t> external_domain_id) {
  if (max_participants < 1 || max_participants > 120) {
    throw std::invalid_argument("LoopbackConfig: max_participants " +
                                std::to_string(max_participants) + " is outside [1, 120]");
  }
  if (xmit_lossiness_per_mille < 0 || xmit_lossiness_per_mille > 1000) {
    throw std::invalid_argument("LoopbackConfig: xmit_lossiness_per_mille " +
                                std::to_string(xmit_lossiness_per_mille) + " is outside [0, 1000]");
  }
  std::string xml =
      "<CycloneDDS><Domain id=\"any\">"
      "<General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"
      "<AllowMulticast>false</AllowMulticast></General>"
      "<Discovery><ParticipantIndex>auto</ParticipantIndex>"
      "<MaxAutoParticipantIndex>" +
      std::to_string(max_participants - 1) +
      "</MaxAutoParticipantIndex>"
      "<Peers><Peer address=\"localhost\"/></Peers>";
  if (external_domain_id) {
    xml += "<ExternalDomainId>" + std::to_string(*external_domain_id) + "</ExternalDomainId>";
  }
  xml += "</Discovery>";
  if (xmit_lossiness_per_mille > 0) {
    xml += "<Internal><Test><XmitLossiness>" + std::to_string(xmit_lossiness_per_mille) +
           "</XmitLossiness></Test></Internal>";
  }
  xml += "</Domain></CycloneDDS>";
  return xml;
}

}  // namespace wardfleet::proto
