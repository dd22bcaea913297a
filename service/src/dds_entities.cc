#include "deformd/service/dds_entities.h"

#include <algorithm>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <stdexcept>
#include <string>

#include "deformd/service/dds_profiles.h"

namespace deformd::service {
namespace {

namespace dds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

// A delete that fails means an entity outlived its parent: a broken ownership invariant in our
// code, not a user error, so it stops the process with a message rather than leak or dangle.
void CheckDeleted(ReturnCode_t rc, const char* what) {
  if (rc != ReturnCode_t::RETCODE_OK) {
    std::fprintf(stderr,
                 "deformd: internal error: Fast DDS refused to delete a %s (code %u); an entity "
                 "made from it is still alive\n",
                 what, static_cast<unsigned>(rc()));
    std::abort();
  }
}

void ApplyCommon(const EndpointQos& qos, dds::ReliabilityQosPolicy& reliability,
                 dds::DurabilityQosPolicy& durability, dds::HistoryQosPolicy& history) {
  reliability.kind =
      qos.reliable ? dds::RELIABLE_RELIABILITY_QOS : dds::BEST_EFFORT_RELIABILITY_QOS;
  durability.kind =
      qos.transient_local ? dds::TRANSIENT_LOCAL_DURABILITY_QOS : dds::VOLATILE_DURABILITY_QOS;
  if (qos.depth > 0) {
    history.kind = dds::KEEP_LAST_HISTORY_QOS;
    history.depth = qos.depth;
  } else {
    history.kind = dds::KEEP_ALL_HISTORY_QOS;
  }
}

eprosima::fastrtps::Duration_t LeaseDuration(double seconds) {
  return eprosima::fastrtps::Duration_t(static_cast<long double>(seconds));
}

}  // namespace

namespace internal {

LivelinessAssertion::LivelinessAssertion(dds::DataWriter& writer, std::chrono::nanoseconds period) {
  thread_ = std::thread([this, &writer, period] {
    std::unique_lock<std::mutex> lock(mutex_);
    while (!stop_.wait_for(lock, period, [this] { return stopping_; })) {
      writer.assert_liveliness();
    }
  });
}

LivelinessAssertion::~LivelinessAssertion() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  stop_.notify_all();
  thread_.join();
}

void WriterLiveliness::Record(const dds::LivelinessChangedStatus& status) {
  const auto guid = eprosima::fastrtps::rtps::iHandle2GUID(status.last_publication_handle);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ForgetUnheard(guid);
    const auto known = std::find(alive_.begin(), alive_.end(), guid);
    if (status.alive_count_change > 0 && known == alive_.end()) {
      alive_.push_back(guid);
    } else if (status.alive_count_change < 0 && known != alive_.end()) {
      alive_.erase(known);
      last_gone_ = std::chrono::steady_clock::now();
    }
    if (status.not_alive_count_change > 0) {
      lost_ += static_cast<std::uint64_t>(status.not_alive_count_change);
      last_lost_ = guid;
    }
  }
  changed_.notify_all();
}

void WriterLiveliness::ForgetUnheard(const eprosima::fastrtps::rtps::GUID_t& guid) {
  unheard_.erase(std::remove_if(unheard_.begin(), unheard_.end(),
                                [&](const auto& u) { return u.first == guid; }),
                 unheard_.end());
}

void WriterLiveliness::RecordMatch(const dds::SubscriptionMatchedStatus& status) {
  const auto guid = eprosima::fastrtps::rtps::iHandle2GUID(status.last_publication_handle);
  std::lock_guard<std::mutex> lock(mutex_);
  ForgetUnheard(guid);
  const bool heard = std::find(alive_.begin(), alive_.end(), guid) != alive_.end();
  if (status.current_count_change > 0 && !heard) {
    unheard_.emplace_back(guid, std::chrono::steady_clock::now());
  }
}

std::vector<eprosima::fastrtps::rtps::GUID_t> WriterLiveliness::unheard(
    std::chrono::steady_clock::duration within) const {
  const auto now = std::chrono::steady_clock::now();
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<eprosima::fastrtps::rtps::GUID_t> out;
  for (const auto& [guid, matched] : unheard_) {
    if (now - matched < within) out.push_back(guid);
  }
  return out;
}

std::vector<eprosima::fastrtps::rtps::GUID_t> WriterLiveliness::alive() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return alive_;
}

std::optional<std::chrono::steady_clock::time_point> WriterLiveliness::last_gone() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return last_gone_;
}

std::uint64_t WriterLiveliness::lost() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return lost_;
}

eprosima::fastrtps::rtps::GUID_t WriterLiveliness::last_lost() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return last_lost_;
}

bool WriterLiveliness::WaitForLost(std::uint64_t seen, std::chrono::milliseconds timeout) const {
  std::unique_lock<std::mutex> lock(mutex_);
  return changed_.wait_for(lock, timeout, [&] { return lost_ > seen; });
}

void ParticipantDeleter::operator()(dds::DomainParticipant* participant) const {
  CheckDeleted(dds::DomainParticipantFactory::get_instance()->delete_participant(participant),
               "participant");
}
void TopicDeleter::operator()(dds::Topic* topic) const {
  CheckDeleted(participant->delete_topic(topic), "topic");
}
void PublisherDeleter::operator()(dds::Publisher* publisher) const {
  CheckDeleted(participant->delete_publisher(publisher), "publisher");
}
void DataWriterDeleter::operator()(dds::DataWriter* writer) const {
  if (const auto* events =
          dynamic_cast<const DomainEvents*>(publisher->get_participant()->get_listener())) {
    events->RemoveEndpoint(writer->guid());
  }
  // Fast DDS 2.9 deletes a writer by releasing its samples in RTPSWriter::deinit without the
  // writer's lock, while the periodic heartbeat (armed as long as one reader has not acknowledged
  // everything: a stopped controller) walks the same history for holes to send as GAPs; a released
  // sample's sequence number reads 0 and the walk counts up to it forever, holding the lock
  // (eProsima/Fast-DDS#4076, fixed in late 2023 for 2.6.x and 2.10.x on, not in 2.9). Emptying the
  // history first, under that lock, leaves deinit nothing to release and the heartbeat nothing to
  // walk. (An empty history "fails" to clear: nothing to do.)
  std::size_t removed = 0;
  writer->clear_history(&removed);
  CheckDeleted(publisher->delete_datawriter(writer), "data writer");
}
void SubscriberDeleter::operator()(dds::Subscriber* subscriber) const {
  CheckDeleted(participant->delete_subscriber(subscriber), "subscriber");
}
void DataReaderDeleter::operator()(dds::DataReader* reader) const {
  if (const auto* events =
          dynamic_cast<const DomainEvents*>(subscriber->get_participant()->get_listener())) {
    events->RemoveEndpoint(reader->guid());
  }
  CheckDeleted(subscriber->delete_datareader(reader), "data reader");
}

TopicPtr MakeTopic(dds::DomainParticipant& participant, const dds::TypeSupport& type,
                   const std::string& name) {
  const std::string& type_name = type.get_type_name();
  if (type.register_type(&participant) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("Fast DDS could not register type " + type_name + " for topic " +
                             name);
  }
  TopicPtr topic(participant.create_topic(name, type_name, dds::TOPIC_QOS_DEFAULT),
                 TopicDeleter{&participant});
  if (!topic) {
    throw std::runtime_error("Fast DDS could not create topic " + name + " of type " + type_name +
                             " (a participant holds one topic per name)");
  }
  return topic;
}

void MatchedReaders::on_publication_matched(dds::DataWriter* /*writer*/,
                                            const dds::PublicationMatchedStatus& info) {
  const auto guid = eprosima::fastrtps::rtps::iHandle2GUID(info.last_subscription_handle);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto known = std::find(readers_.begin(), readers_.end(), guid);
    if (info.current_count_change > 0 && known == readers_.end()) {
      readers_.push_back(guid);
    } else if (info.current_count_change < 0 && known != readers_.end()) {
      readers_.erase(known);
    }
  }
  changed_.notify_all();
}

bool MatchedReaders::WaitForParticipant(const eprosima::fastrtps::rtps::GuidPrefix_t& prefix,
                                        std::chrono::milliseconds timeout) const {
  std::unique_lock<std::mutex> lock(mutex_);
  return changed_.wait_for(lock, timeout, [&] {
    return std::any_of(readers_.begin(), readers_.end(),
                       [&](const auto& guid) { return guid.guidPrefix == prefix; });
  });
}

std::pair<PublisherPtr, DataWriterPtr> MakeWriter(dds::DomainParticipant& participant,
                                                  dds::Topic& topic, const EndpointQos& qos,
                                                  MatchedReaders* matched) {
  PublisherPtr publisher(participant.create_publisher(dds::PUBLISHER_QOS_DEFAULT),
                         PublisherDeleter{&participant});
  if (!publisher) {
    throw std::runtime_error("Fast DDS could not create a publisher for " + topic.get_name());
  }
  dds::DataWriterQos writer_qos = publisher->get_default_datawriter_qos();
  ApplyCommon(qos, writer_qos.reliability(), writer_qos.durability(), writer_qos.history());
  writer_qos.publish_mode().kind =
      qos.asynchronous ? dds::ASYNCHRONOUS_PUBLISH_MODE : dds::SYNCHRONOUS_PUBLISH_MODE;
  if (qos.heartbeat_on_demand) {
    // assert_liveliness of a MANUAL_BY_TOPIC writer sends a heartbeat to every matched reader.
    writer_qos.liveliness().kind = dds::MANUAL_BY_TOPIC_LIVELINESS_QOS;
  }
  if (qos.liveliness_lease_s > 0.0) {
    writer_qos.liveliness().lease_duration = LeaseDuration(qos.liveliness_lease_s);
    // How often the participant asserts its AUTOMATIC writers: well within the lease, so that
    // one lost announcement does not end it.
    writer_qos.liveliness().announcement_period = LeaseDuration(qos.liveliness_lease_s / 3.0);
  }
  if (qos.exclusive_ownership) {
    writer_qos.ownership().kind = dds::EXCLUSIVE_OWNERSHIP_QOS;
    writer_qos.ownership_strength().value = qos.ownership_strength;
  }
  DataWriterPtr writer(publisher->create_datawriter(&topic, writer_qos, matched,
                                                    matched ? dds::StatusMask::publication_matched()
                                                            : dds::StatusMask::none()),
                       DataWriterDeleter{publisher.get()});
  if (!writer) {
    throw std::runtime_error("Fast DDS could not create a writer on " + topic.get_name());
  }
  if (const auto* events = dynamic_cast<const DomainEvents*>(participant.get_listener())) {
    events->AddEndpoint(writer->guid(), false);
  }
  return {std::move(publisher), std::move(writer)};
}

std::pair<SubscriberPtr, DataReaderPtr> MakeReader(dds::DomainParticipant& participant,
                                                   dds::Topic& topic, const EndpointQos& qos,
                                                   dds::DataReaderListener* listener) {
  SubscriberPtr subscriber(participant.create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT),
                           SubscriberDeleter{&participant});
  if (!subscriber) {
    throw std::runtime_error("Fast DDS could not create a subscriber for " + topic.get_name());
  }
  dds::DataReaderQos reader_qos = subscriber->get_default_datareader_qos();
  ApplyCommon(qos, reader_qos.reliability(), reader_qos.durability(), reader_qos.history());
  if (qos.liveliness_lease_s > 0.0) {
    // Fast DDS 2.9 watches a writer's liveliness only for a reader with a finite lease, by that
    // lease and the reader's kind (StatefulReader::matched_writer_add); and it asserts every
    // writer it watches as AUTOMATIC whenever any one of them is asserted (LivelinessManager::
    // assert_liveliness), so a dead writer stays alive beside a live one. Watched as
    // MANUAL_BY_TOPIC, each writer is asserted only by its own heartbeats and samples.
    reader_qos.liveliness().lease_duration = LeaseDuration(qos.liveliness_lease_s);
    if (qos.heartbeat_on_demand) {
      reader_qos.liveliness().kind = dds::MANUAL_BY_TOPIC_LIVELINESS_QOS;
    }
  }
  if (qos.exclusive_ownership) {
    reader_qos.ownership().kind = dds::EXCLUSIVE_OWNERSHIP_QOS;
  }
  DataReaderPtr reader(
      subscriber->create_datareader(&topic, reader_qos, listener,
                                    dds::StatusMask::data_available()
                                        << dds::StatusMask::liveliness_changed()
                                        << dds::StatusMask::subscription_matched()),
      DataReaderDeleter{subscriber.get()});
  if (!reader) {
    throw std::runtime_error("Fast DDS could not create a reader on " + topic.get_name());
  }
  if (const auto* events = dynamic_cast<const DomainEvents*>(participant.get_listener())) {
    events->AddEndpoint(reader->guid(), true);
  }
  return {std::move(subscriber), std::move(reader)};
}

}  // namespace internal

void DomainEvents::on_participant_discovery(
    dds::DomainParticipant* /*participant*/,
    eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) {
  using Status = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
  std::lock_guard<std::mutex> lock(mutex_);
  if (info.status == Status::DISCOVERED_PARTICIPANT ||
      info.status == Status::CHANGED_QOS_PARTICIPANT) {
    vendors_[info.info.m_guid.guidPrefix] = info.info.m_VendorId;
    names_[info.info.m_guid.guidPrefix] = info.info.m_participantName.to_string();
  } else {
    vendors_.erase(info.info.m_guid.guidPrefix);
    names_.erase(info.info.m_guid.guidPrefix);
  }
}

std::vector<eprosima::fastrtps::rtps::GuidPrefix_t> DomainEvents::ParticipantsNamed(
    const std::string& name) const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<eprosima::fastrtps::rtps::GuidPrefix_t> named;
  for (const auto& [prefix, participant_name] : names_) {
    if (participant_name == name) named.push_back(prefix);
  }
  return named;
}

void DomainEvents::on_offered_incompatible_qos(dds::DataWriter* writer,
                                               const dds::OfferedIncompatibleQosStatus& status) {
  incompatible_qos_.fetch_add(status.total_count_change);
  std::fprintf(stderr,
               "deformd: warning: a reader of %s does not match deformd's writer: its %s QoS is "
               "incompatible with what deformd offers (%u such readers so far)\n",
               writer->get_topic()->get_name().c_str(),
               QosPolicyName(status.last_policy_id).c_str(), status.total_count);
}

void DomainEvents::on_requested_incompatible_qos(
    dds::DataReader* reader, const dds::RequestedIncompatibleQosStatus& status) {
  incompatible_qos_.fetch_add(status.total_count_change);
  std::fprintf(stderr,
               "deformd: warning: a writer of %s does not match deformd's reader: its %s QoS is "
               "incompatible with what deformd requests (%u such writers so far)\n",
               reader->get_topicdescription()->get_name().c_str(),
               QosPolicyName(status.last_policy_id).c_str(), status.total_count);
}

std::optional<eprosima::fastrtps::rtps::VendorId_t> DomainEvents::VendorOf(
    const eprosima::fastrtps::rtps::GuidPrefix_t& prefix) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = vendors_.find(prefix);
  if (it == vendors_.end()) {
    return std::nullopt;
  }
  return it->second;
}

DomainEvents::Endpoints DomainEvents::endpoints() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return endpoints_;
}

void DomainEvents::AddEndpoint(const eprosima::fastrtps::rtps::GUID_t& guid, bool is_reader) const {
  std::lock_guard<std::mutex> lock(mutex_);
  (is_reader ? endpoints_.readers : endpoints_.writers).push_back(guid);
}

void DomainEvents::RemoveEndpoint(const eprosima::fastrtps::rtps::GUID_t& guid) const {
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto* list : {&endpoints_.readers, &endpoints_.writers}) {
    list->erase(std::remove(list->begin(), list->end(), guid), list->end());
  }
}

std::string QosPolicyName(dds::QosPolicyId_t id) {
  switch (id) {
    case dds::DURABILITY_QOS_POLICY_ID:
      return "DURABILITY";
    case dds::DEADLINE_QOS_POLICY_ID:
      return "DEADLINE";
    case dds::LATENCYBUDGET_QOS_POLICY_ID:
      return "LATENCY_BUDGET";
    case dds::OWNERSHIP_QOS_POLICY_ID:
      return "OWNERSHIP";
    case dds::LIVELINESS_QOS_POLICY_ID:
      return "LIVELINESS";
    case dds::RELIABILITY_QOS_POLICY_ID:
      return "RELIABILITY";
    case dds::DESTINATIONORDER_QOS_POLICY_ID:
      return "DESTINATION_ORDER";
    case dds::PRESENTATION_QOS_POLICY_ID:
      return "PRESENTATION";
    case dds::PARTITION_QOS_POLICY_ID:
      return "PARTITION";
    case dds::DATAREPRESENTATION_QOS_POLICY_ID:
      return "DATA_REPRESENTATION";
    case dds::DISABLEPOSITIVEACKS_QOS_POLICY_ID:
      return "DISABLE_POSITIVE_ACKS";
    default:
      return "QoS policy " + std::to_string(static_cast<int>(id));
  }
}

Participant::Participant(std::uint32_t domain_id, const std::string& name,
                         const SecurityOptions& security)
    : events_(std::make_unique<DomainEvents>()), domain_id_(domain_id) {
  if (domain_id > kMaxDomainId) {
    throw std::runtime_error("DDS domain id " + std::to_string(domain_id) +
                             " is out of range: use 0.." + std::to_string(kMaxDomainId));
  }
  dds::DomainParticipantQos qos = DeformdParticipantQos();  // Throws without a deformd profile.
  qos.name(name);
  const bool secured = ApplySecurity(security, qos);
  // As rmw_fastrtps_cpp: ROS 2 tools read a participant's security enclave from its user data.
  const std::string enclave = EnclaveUserData(security);
  qos.user_data().data_vec(
      std::vector<eprosima::fastrtps::rtps::octet>(enclave.begin(), enclave.end()));
  // Incompatible QoS of any endpoint comes here (the endpoints' own listeners do not take it).
  participant_.reset(dds::DomainParticipantFactory::get_instance()->create_participant(
      static_cast<dds::DomainId_t>(domain_id), qos, events_.get(),
      dds::StatusMask::offered_incompatible_qos()
          << dds::StatusMask::requested_incompatible_qos()));
  if (!participant_) {
    throw std::runtime_error(
        "Fast DDS could not create a participant on domain " + std::to_string(domain_id) +
        (secured ? " with DDS Security from enclave " + security.enclave + " of keystore " +
                       security.keystore +
                       " (see its error above: are the certificate and key a pair signed by the "
                       "identity CA, and governance and permissions signed by the permissions CA?)"
                 : std::string(" (see its error above)")));
  }
}

}  // namespace deformd::service
