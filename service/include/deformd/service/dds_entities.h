// RAII owners of Fast DDS entities: participant, topic, writer (with its publisher) and reader
// (with its subscriber and a listener that only queues samples). Each owns its entity uniquely and
// deletes it in its destructor; a constructor that fails half-way leaves nothing behind.
//
// Lifetime rule: a Topic, Writer or Reader must be destroyed before the Participant it was made
// from, and a Writer/Reader before its Topic. Declare them in that order (participant first) in the
// owning class and C++ destroys them in the right one. Breaking the rule aborts with a message.
#pragma once

#include <fastdds/rtps/common/WriteParams.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/common/VendorId_t.hpp>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "deformd/service/bounded_queue.h"
#include "deformd/service/security.h"

namespace deformd::service {

/// Largest domain id whose well-known UDP ports still fit in 16 bits (RTPS port mapping).
inline constexpr std::uint32_t kMaxDomainId = 232;

/// QoS of one endpoint, on top of the loaded profile's defaults (which set heartbeat timing).
struct EndpointQos {
  bool reliable = true;
  bool transient_local = false;
  /// KEEP_LAST depth; 0 means KEEP_ALL.
  std::int32_t depth = 1;
  /// Writers only: send from Fast DDS's own thread (the safe mode for large fragmented samples).
  bool asynchronous = false;
  /// Writers only: liveliness MANUAL_BY_TOPIC (lease infinite), so that Writer::SendHeartbeat can
  /// send every matched reader a heartbeat whether or not it has anything to acknowledge.
  /// Compatible with readers that ask for the default (AUTOMATIC).
  bool heartbeat_on_demand = false;
  /// Writers: the liveliness lease they declare (AUTOMATIC, asserted by the participant; with
  /// heartbeat_on_demand MANUAL_BY_TOPIC, asserted by the Writer every third of the lease).
  /// Readers: the lease they request, so that a writer that misses it is reported lost
  /// (Reader::writers_lost); with heartbeat_on_demand (the topic's writers have it) requested
  /// MANUAL_BY_TOPIC, so that each writer is watched on its own. A writer whose lease is longer
  /// does not match. 0: infinite.
  double liveliness_lease_s = 0.0;
  /// EXCLUSIVE ownership: a reader takes each sample only from the strongest writer alive; a
  /// SHARED reader does not match an EXCLUSIVE writer, nor the other way round. False: SHARED.
  bool exclusive_ownership = false;
  /// Writers with exclusive_ownership: their OWNERSHIP_STRENGTH.
  std::uint32_t ownership_strength = 0;
};

/// What happens when a reader's queue is full: refuse the new sample (counted as refused) or make
/// room by dropping the oldest (counted as dropped; for "latest wins" topics).
enum class QueueOverflow { kRefuseNew, kDropOldest };

namespace internal {
struct ParticipantDeleter {
  void operator()(eprosima::fastdds::dds::DomainParticipant* participant) const;
};
struct TopicDeleter {
  eprosima::fastdds::dds::DomainParticipant* participant;
  void operator()(eprosima::fastdds::dds::Topic* topic) const;
};
struct PublisherDeleter {
  eprosima::fastdds::dds::DomainParticipant* participant;
  void operator()(eprosima::fastdds::dds::Publisher* publisher) const;
};
struct DataWriterDeleter {
  eprosima::fastdds::dds::Publisher* publisher;
  void operator()(eprosima::fastdds::dds::DataWriter* writer) const;
};
struct SubscriberDeleter {
  eprosima::fastdds::dds::DomainParticipant* participant;
  void operator()(eprosima::fastdds::dds::Subscriber* subscriber) const;
};
struct DataReaderDeleter {
  eprosima::fastdds::dds::Subscriber* subscriber;
  void operator()(eprosima::fastdds::dds::DataReader* reader) const;
};

using TopicPtr = std::unique_ptr<eprosima::fastdds::dds::Topic, TopicDeleter>;
using PublisherPtr = std::unique_ptr<eprosima::fastdds::dds::Publisher, PublisherDeleter>;
using DataWriterPtr = std::unique_ptr<eprosima::fastdds::dds::DataWriter, DataWriterDeleter>;
using SubscriberPtr = std::unique_ptr<eprosima::fastdds::dds::Subscriber, SubscriberDeleter>;
using DataReaderPtr = std::unique_ptr<eprosima::fastdds::dds::DataReader, DataReaderDeleter>;

/// Registers `type` (no-op when already registered) and creates the topic.
/// @throws std::runtime_error naming the topic when Fast DDS refuses.
TopicPtr MakeTopic(eprosima::fastdds::dds::DomainParticipant& participant,
                   const eprosima::fastdds::dds::TypeSupport& type, const std::string& name);
/// The readers a writer is matched with, kept from its match events: Fast DDS 2.9's
/// DataWriter::get_matched_subscriptions is unsupported, and a service must know whether the reply
/// reader of one requester has been discovered (discovery is not symmetric: the requester's
/// request writer can be known long before its reply reader, and a VOLATILE reply written before
/// then goes to nobody).
class MatchedReaders : public eprosima::fastdds::dds::DataWriterListener {
 public:
  void on_publication_matched(
      eprosima::fastdds::dds::DataWriter* writer,
      const eprosima::fastdds::dds::PublicationMatchedStatus& info) override;
  /// Waits until a reader of the participant `prefix` is matched. Safety net only: false on
  /// `timeout`.
  bool WaitForParticipant(const eprosima::fastrtps::rtps::GuidPrefix_t& prefix,
                          std::chrono::milliseconds timeout) const;

 private:
  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  std::vector<eprosima::fastrtps::rtps::GUID_t> readers_;
};

/// Creates a publisher and, on it, a writer on `topic` with the profile's defaults plus `qos`,
/// telling `matched` of every reader matched or lost.
/// @throws std::runtime_error naming the topic when Fast DDS refuses.
std::pair<PublisherPtr, DataWriterPtr> MakeWriter(
    eprosima::fastdds::dds::DomainParticipant& participant, eprosima::fastdds::dds::Topic& topic,
    const EndpointQos& qos, MatchedReaders* matched = nullptr);
/// Creates a subscriber and, on it, a reader on `topic` calling `listener` for data.
/// @throws std::runtime_error naming the topic when Fast DDS refuses.
std::pair<SubscriberPtr, DataReaderPtr> MakeReader(
    eprosima::fastdds::dds::DomainParticipant& participant, eprosima::fastdds::dds::Topic& topic,
    const EndpointQos& qos, eprosima::fastdds::dds::DataReaderListener* listener);
/// Polls `count()` every few milliseconds until it reaches `n` or `timeout` passes.
template <typename Count>
bool WaitUntilCount(Count count, int n, std::chrono::milliseconds timeout);
}  // namespace internal

/// What a participant hears about the rest of the domain: the DDS vendor of every remote
/// participant (by GUID prefix, from its discovery data), and every endpoint of this participant
/// whose QoS is incompatible with a remote one's (logged on stderr with the policy, and counted).
/// Callbacks only record; they run on Fast DDS's threads.
class DomainEvents : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  void on_participant_discovery(eprosima::fastdds::dds::DomainParticipant* participant,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override;
  void on_offered_incompatible_qos(
      eprosima::fastdds::dds::DataWriter* writer,
      const eprosima::fastdds::dds::OfferedIncompatibleQosStatus& status) override;
  void on_requested_incompatible_qos(
      eprosima::fastdds::dds::DataReader* reader,
      const eprosima::fastdds::dds::RequestedIncompatibleQosStatus& status) override;

  /// The vendor of the participant whose GUID prefix is `prefix`, if it has been discovered.
  std::optional<eprosima::fastrtps::rtps::VendorId_t> VendorOf(
      const eprosima::fastrtps::rtps::GuidPrefix_t& prefix) const;
  /// The remote participants discovered (and not since lost) whose name is `name`.
  std::vector<eprosima::fastrtps::rtps::GuidPrefix_t> ParticipantsNamed(
      const std::string& name) const;
  /// Remote endpoints found incompatible with one of this participant's, since it started.
  std::uint64_t incompatible_qos() const { return incompatible_qos_.load(); }

  /// The readers and writers this participant has (what ros_discovery_info lists).
  struct Endpoints {
    std::vector<eprosima::fastrtps::rtps::GUID_t> readers;
    std::vector<eprosima::fastrtps::rtps::GUID_t> writers;
  };
  Endpoints endpoints() const;
  /// Kept by MakeWriter / MakeReader and the deleters, which reach this through the participant's
  /// (const) listener: bookkeeping only, hence const.
  void AddEndpoint(const eprosima::fastrtps::rtps::GUID_t& guid, bool is_reader) const;
  void RemoveEndpoint(const eprosima::fastrtps::rtps::GUID_t& guid) const;

 private:
  mutable std::mutex mutex_;
  mutable Endpoints endpoints_;
  std::map<eprosima::fastrtps::rtps::GuidPrefix_t, eprosima::fastrtps::rtps::VendorId_t> vendors_;
  std::map<eprosima::fastrtps::rtps::GuidPrefix_t, std::string> names_;
  std::atomic<std::uint64_t> incompatible_qos_{0};
};

/// The name of a QoS policy as DDS names it (e.g. "DURABILITY"), for messages.
std::string QosPolicyName(eprosima::fastdds::dds::QosPolicyId_t id);

/// A DomainParticipant made from the loaded deformd profile (see dds_profiles.h). Move-only.
class Participant {
 public:
  /// Creates a participant on `domain_id` named `name` (shown by discovery tools), with DDS
  /// Security from `security`'s enclave when it names a keystore.
  /// @pre A deformd profile is loaded (LoadProfiles). @throws std::runtime_error when no deformd
  ///   profile is loaded (saying how to load one), when domain_id > 232, when the enclave is
  ///   incomplete (see ApplySecurity), or when Fast DDS refuses.
  Participant(std::uint32_t domain_id, const std::string& name,
              const SecurityOptions& security = SecurityOptions());

  eprosima::fastdds::dds::DomainParticipant& get() const { return *participant_; }
  std::uint32_t domain_id() const { return domain_id_; }
  const DomainEvents& events() const { return *events_; }

 private:
  std::unique_ptr<DomainEvents> events_;  // Outlives the participant that calls it.
  std::unique_ptr<eprosima::fastdds::dds::DomainParticipant, internal::ParticipantDeleter>
      participant_;
  std::uint32_t domain_id_;
};

/// A topic of the fastddsgen type `PubSubType` (e.g. octomap_msgs::msg::OctomapPubSubType), whose
/// registered name is the ROS 2 one. A participant may hold one Topic per name.
template <typename PubSubType>
class Topic {
 public:
  using Data = typename PubSubType::type;

  /// @throws std::runtime_error naming the topic when Fast DDS refuses.
  Topic(Participant& participant, const std::string& name)
      : participant_(&participant.get()),
        topic_(internal::MakeTopic(participant.get(),
                                   eprosima::fastdds::dds::TypeSupport(new PubSubType()), name)) {}

  eprosima::fastdds::dds::Topic& get() const { return *topic_; }
  eprosima::fastdds::dds::DomainParticipant& participant() const { return *participant_; }
  std::string name() const { return topic_->get_name(); }
  std::string type_name() const { return topic_->get_type_name(); }

 private:
  eprosima::fastdds::dds::DomainParticipant* participant_;
  internal::TopicPtr topic_;
};

namespace internal {
/// Asserts the liveliness of one MANUAL_BY_TOPIC writer every `period` on its own thread (each
/// assertion also sends the writer's readers a heartbeat), from construction to destruction.
class LivelinessAssertion {
 public:
  LivelinessAssertion(eprosima::fastdds::dds::DataWriter& writer, std::chrono::nanoseconds period);
  ~LivelinessAssertion();
  LivelinessAssertion(const LivelinessAssertion&) = delete;
  LivelinessAssertion& operator=(const LivelinessAssertion&) = delete;

 private:
  std::mutex mutex_;
  std::condition_variable stop_;
  bool stopping_ = false;
  std::thread thread_;
};
}  // namespace internal

namespace internal {
/// What a reader's liveliness events said: how many times a writer missed its lease, and which
/// one last. Recorded on Fast DDS's thread, read on the owner's.
class WriterLiveliness {
 public:
  void Record(const eprosima::fastdds::dds::LivelinessChangedStatus& status);
  std::uint64_t lost() const;
  eprosima::fastrtps::rtps::GUID_t last_lost() const;
  bool WaitForLost(std::uint64_t seen, std::chrono::milliseconds timeout) const;
  /// A writer matched or unmatched (the reader's subscription-matched status).
  void RecordMatch(const eprosima::fastdds::dds::SubscriptionMatchedStatus& status);
  /// The writers alive now, by their liveliness events.
  std::vector<eprosima::fastrtps::rtps::GUID_t> alive() const;
  /// The writers matched less than `within` ago that no liveliness event has named yet: a writer
  /// is matched before its first assertion arrives.
  std::vector<eprosima::fastrtps::rtps::GUID_t> unheard(
      std::chrono::steady_clock::duration within) const;
  /// When a writer last stopped being alive (lost or gone), if one did.
  std::optional<std::chrono::steady_clock::time_point> last_gone() const;

 private:
  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  std::uint64_t lost_ = 0;
  eprosima::fastrtps::rtps::GUID_t last_lost_;
  std::vector<eprosima::fastrtps::rtps::GUID_t> alive_;
  std::optional<std::chrono::steady_clock::time_point> last_gone_;
  std::vector<std::pair<eprosima::fastrtps::rtps::GUID_t, std::chrono::steady_clock::time_point>>
      unheard_;  // matched, with when, and not yet named by a liveliness event.
  void ForgetUnheard(const eprosima::fastrtps::rtps::GUID_t& guid);  // @pre mutex_ held.
};
}  // namespace internal

/// A DataWriter on its own Publisher.
template <typename PubSubType>
class Writer {
 public:
  using Data = typename PubSubType::type;

  /// @throws std::runtime_error naming the topic when Fast DDS refuses.
  Writer(Topic<PubSubType>& topic, const EndpointQos& qos)
      : matched_(std::make_unique<internal::MatchedReaders>()) {
    auto [publisher, writer] =
        internal::MakeWriter(topic.participant(), topic.get(), qos, matched_.get());
    publisher_ = std::move(publisher);
    writer_ = std::move(writer);
    if (qos.heartbeat_on_demand && qos.liveliness_lease_s > 0.0) {
      assertion_ = std::make_unique<internal::LivelinessAssertion>(
          *writer_, std::chrono::duration_cast<std::chrono::nanoseconds>(
                        std::chrono::duration<double>(qos.liveliness_lease_s / 3.0)));
    }
  }

  /// Publishes one sample. @return false when Fast DDS refuses (e.g. history full past blocking).
  bool Write(const Data& sample) { return writer_->write(const_cast<Data*>(&sample)); }

  /// Publishes one sample with `params` (related_sample_identity for replies); on return
  /// params.sample_identity() is the identity the sample went out with.
  bool Write(const Data& sample, eprosima::fastrtps::rtps::WriteParams& params) {
    return writer_->write(const_cast<Data*>(&sample), params);
  }

  /// Sends every matched reader a heartbeat now (with the writer's current first and last
  /// sequence numbers). @pre made with EndpointQos::heartbeat_on_demand. @return false otherwise,
  /// or when Fast DDS refuses.
  bool SendHeartbeat() { return writer_->assert_liveliness() == ReturnOk(); }

  /// Waits until at least `n` readers are matched. Safety net only: returns false on `timeout`.
  bool WaitForReaders(int n, std::chrono::milliseconds timeout) const {
    return internal::WaitUntilCount([this] { return matched_readers(); }, n, timeout);
  }

  /// Waits until every matched reliable reader acknowledged every sample written so far.
  bool WaitForAcknowledgments(std::chrono::milliseconds timeout) const {
    const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(timeout).count();
    eprosima::fastrtps::Duration_t t(static_cast<std::int32_t>(ns / 1000000000),
                                     static_cast<std::uint32_t>(ns % 1000000000));
    return writer_->wait_for_acknowledgments(t) == ReturnOk();
  }

  /// Waits until a reader of the participant whose GUID prefix is `participant` is matched (e.g.
  /// the reply reader of the client whose request writer is known). Safety net only: returns false
  /// on `timeout`.
  bool WaitForReaderOf(const eprosima::fastrtps::rtps::GuidPrefix_t& participant,
                       std::chrono::milliseconds timeout) const {
    return matched_->WaitForParticipant(participant, timeout);
  }

  int matched_readers() const {
    eprosima::fastdds::dds::PublicationMatchedStatus status;
    writer_->get_publication_matched_status(status);
    return status.current_count;
  }

  const eprosima::fastrtps::rtps::GUID_t& guid() const { return writer_->guid(); }

 private:
  static eprosima::fastrtps::types::ReturnCode_t ReturnOk() {
    return eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
  }

  std::unique_ptr<internal::MatchedReaders> matched_;  // Outlives the writer that calls it.
  internal::PublisherPtr publisher_;
  internal::DataWriterPtr writer_;                            // After publisher_: destroyed first.
  std::unique_ptr<internal::LivelinessAssertion> assertion_;  // Ends before the writer goes.
};

/// A sample as a reader received it, with the identities a ROS 2 style service needs.
template <typename Data>
struct Received {
  Data data;
  /// The writer GUID and sequence number the sample was written with.
  eprosima::fastrtps::rtps::SampleIdentity sample_identity;
  /// For replies: the identity of the request it answers (unknown for plain topics).
  eprosima::fastrtps::rtps::SampleIdentity related_sample_identity;
  eprosima::fastrtps::rtps::Time_t source_timestamp;
  /// When this reader received it (wall clock), for latency and jitter figures.
  eprosima::fastrtps::rtps::Time_t reception_timestamp;
};

/// A DataReader on its own Subscriber whose listener only takes samples and moves them onto a
/// bounded queue; the owner's thread pops them from queue(). No other work runs in the callback.
template <typename PubSubType>
class Reader {
 public:
  using Data = typename PubSubType::type;

  /// @pre queue_capacity > 0. @throws std::runtime_error naming the topic when Fast DDS refuses,
  ///   std::invalid_argument when queue_capacity is 0.
  Reader(Topic<PubSubType>& topic, const EndpointQos& qos, std::size_t queue_capacity,
         QueueOverflow overflow)
      : queue_(std::make_unique<BoundedQueue<Received<Data>>>(queue_capacity)),
        liveliness_(std::make_unique<internal::WriterLiveliness>()),
        listener_(std::make_unique<QueueingListener>(*queue_, overflow, *liveliness_)) {
    auto [subscriber, reader] =
        internal::MakeReader(topic.participant(), topic.get(), qos, listener_.get());
    subscriber_ = std::move(subscriber);
    reader_ = std::move(reader);
  }

  ~Reader() {
    // The reader goes first (member order), so no callback can reach the listener or the queue
    // after they are gone; closing first wakes a consumer blocked in Pop.
    if (queue_) {
      queue_->Close();
    }
  }
  Reader(Reader&&) noexcept = default;
  Reader& operator=(Reader&&) noexcept = default;

  BoundedQueue<Received<Data>>& queue() { return *queue_; }

  /// Waits until at least `n` writers are matched. Safety net only: returns false on `timeout`.
  bool WaitForWriters(int n, std::chrono::milliseconds timeout) const {
    return internal::WaitUntilCount([this] { return matched_writers(); }, n, timeout);
  }

  /// Writers of this topic that missed their liveliness lease since the reader was made (each
  /// time one did), with a lease requested (EndpointQos::liveliness_lease_s); 0 otherwise.
  std::uint64_t writers_lost() const { return liveliness_->lost(); }
  /// Waits until writers_lost() exceeds `seen`. Safety net only: false on `timeout`.
  bool WaitForWriterLost(std::uint64_t seen, std::chrono::milliseconds timeout) const {
    return liveliness_->WaitForLost(seen, timeout);
  }
  /// The GUID of the writer lost last (unknown before any).
  eprosima::fastrtps::rtps::GUID_t last_writer_lost() const { return liveliness_->last_lost(); }
  /// The matched writers whose liveliness holds, with a lease requested.
  std::vector<eprosima::fastrtps::rtps::GUID_t> writers_alive() const {
    return liveliness_->alive();
  }
  /// When a matched writer last stopped being alive (lost its lease, or went), if one did.
  std::optional<std::chrono::steady_clock::time_point> last_writer_gone() const {
    return liveliness_->last_gone();
  }
  /// The writers matched less than `within` ago whose liveliness no event has reported yet.
  std::vector<eprosima::fastrtps::rtps::GUID_t> writers_unheard(
      std::chrono::steady_clock::duration within) const {
    return liveliness_->unheard(within);
  }

  int matched_writers() const {
    eprosima::fastdds::dds::SubscriptionMatchedStatus status;
    reader_->get_subscription_matched_status(status);
    return status.current_count;
  }

  const eprosima::fastrtps::rtps::GUID_t& guid() const { return reader_->guid(); }

 private:
  class QueueingListener : public eprosima::fastdds::dds::DataReaderListener {
   public:
    QueueingListener(BoundedQueue<Received<Data>>& queue, QueueOverflow overflow,
                     internal::WriterLiveliness& liveliness)
        : queue_(queue), overflow_(overflow), liveliness_(liveliness) {}

    void on_liveliness_changed(
        eprosima::fastdds::dds::DataReader* /*reader*/,
        const eprosima::fastdds::dds::LivelinessChangedStatus& status) override {
      liveliness_.Record(status);
    }

    void on_subscription_matched(
        eprosima::fastdds::dds::DataReader* /*reader*/,
        const eprosima::fastdds::dds::SubscriptionMatchedStatus& status) override {
      liveliness_.RecordMatch(status);
    }

    void on_data_available(eprosima::fastdds::dds::DataReader* reader) override {
      Received<Data> received;
      eprosima::fastdds::dds::SampleInfo info;
      while (reader->take_next_sample(&received.data, &info) ==
             eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) {
          continue;  // Disposal or unregistration: no sample to hand over.
        }
        received.sample_identity = info.sample_identity;
        received.related_sample_identity = info.related_sample_identity;
        received.source_timestamp = info.source_timestamp;
        received.reception_timestamp = info.reception_timestamp;
        if (overflow_ == QueueOverflow::kDropOldest) {
          queue_.PushDropOldest(std::move(received));
        } else {
          queue_.TryPush(std::move(received));
        }
        received = Received<Data>();
      }
    }

   private:
    BoundedQueue<Received<Data>>& queue_;
    const QueueOverflow overflow_;
    internal::WriterLiveliness& liveliness_;
  };

  // Order matters: the reader is destroyed first, then the subscriber, then listener and queue.
  std::unique_ptr<BoundedQueue<Received<Data>>> queue_;
  std::unique_ptr<internal::WriterLiveliness> liveliness_;
  std::unique_ptr<QueueingListener> listener_;
  internal::SubscriberPtr subscriber_;
  internal::DataReaderPtr reader_;
};

template <typename Count>
bool internal::WaitUntilCount(Count count, int n, std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (count() < n) {
    if (std::chrono::steady_clock::now() >= until) {
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

}  // namespace deformd::service
