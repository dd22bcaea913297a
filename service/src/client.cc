#include "deformd/service/client.h"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "deformd/msg/ServiceStatusPubSubTypes.h"
#include "deformd/msg/TrajectoryChunkPubSubTypes.h"
#include "deformd/service/dds_entities.h"
#include "deformd/service/dds_profiles.h"
#include "deformd/service/topics.h"
#include "deformd/srv/PlanPubSubTypes.h"
#include "octomap_msgs/msg/OctomapPubSubTypes.h"

namespace deformd::service {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

milliseconds Left(Clock::time_point until) {
  const auto left = std::chrono::duration_cast<milliseconds>(until - Clock::now());
  return left.count() > 0 ? left : milliseconds(0);
}

Participant MakeParticipant(const std::string& profile, std::uint32_t domain_id,
                            const SecurityOptions& security) {
  LoadProfiles(profile);
  return Participant(domain_id, "deformd client", security);
}

// A reader of deformd's `qos` as `client` asks for it; `owned`: a topic whose writers use
// EXCLUSIVE ownership under an ha role (ServedQos).
EndpointQos ReaderQos(EndpointQos qos, const ClientQos& client, bool owned) {
  qos.liveliness_lease_s = client.liveliness_lease_s;
  qos.exclusive_ownership = owned && client.exclusive_ownership;
  return qos;
}

const ClientQos& Checked(const ClientQos& qos) {
  if (!std::isfinite(qos.liveliness_lease_s) || qos.liveliness_lease_s < 0.0) {
    throw std::invalid_argument("the liveliness lease must be a number of seconds >= 0 (0: none)");
  }
  return qos;
}

}  // namespace

// Members in creation order; C++ destroys them in reverse, endpoints before topics before the
// participant. The map writer is made on first use.
struct Client::Impl {
  Impl(const std::string& profile, std::uint32_t domain_id, const ClientQos& given_qos,
       const SecurityOptions& security)
      : qos(Checked(given_qos)),
        participant(MakeParticipant(profile, domain_id, security)),
        request_topic(participant, kPlanRequestTopic),
        reply_topic(participant, kPlanReplyTopic),
        status_topic(participant, kStatusTopic),
        map_topic(participant, kOctomapTopic),
        request_writer(request_topic, kServiceQos),
        reply_reader(reply_topic, ReaderQos(kServiceReplyQos, qos, true), 64,
                     QueueOverflow::kDropOldest),
        status_reader(status_topic, ReaderQos(kStatusQos, qos, false), 4,
                      QueueOverflow::kDropOldest) {}

  const ClientQos qos;
  Participant participant;
  Topic<deformd::srv::Plan_RequestPubSubType> request_topic;
  Topic<deformd::srv::Plan_ResponsePubSubType> reply_topic;
  Topic<deformd::msg::ServiceStatusPubSubType> status_topic;
  Topic<octomap_msgs::msg::OctomapPubSubType> map_topic;
  Writer<deformd::srv::Plan_RequestPubSubType> request_writer;
  Reader<deformd::srv::Plan_ResponsePubSubType> reply_reader;
  Reader<deformd::msg::ServiceStatusPubSubType> status_reader;
  std::optional<Writer<octomap_msgs::msg::OctomapPubSubType>> map_writer;
  std::string last_replier;
  // Made by SubscribeTrajectory; the reader is declared after its topic, so it goes first.
  std::optional<Topic<deformd::msg::TrajectoryChunkPubSubType>> trajectory_topic;
  std::optional<Reader<deformd::msg::TrajectoryChunkPubSubType>> trajectory_reader;

  Reader<deformd::msg::TrajectoryChunkPubSubType>& trajectory() {
    if (!trajectory_reader) {
      throw std::logic_error("Client: call SubscribeTrajectory before reading trajectories");
    }
    return *trajectory_reader;
  }
};

Client::Client(const std::string& profile, std::uint32_t domain_id, const SecurityOptions& security)
    : Client(profile, domain_id, ClientQos{}, security) {}
Client::Client(const std::string& profile, std::uint32_t domain_id, const ClientQos& qos,
               const SecurityOptions& security)
    : impl_(std::make_unique<Impl>(profile, domain_id, qos, security)) {}
Client::~Client() = default;
Client::Client(Client&&) noexcept = default;
Client& Client::operator=(Client&&) noexcept = default;

bool Client::WaitForService(milliseconds timeout) {
  const auto until = Clock::now() + timeout;
  return impl_->request_writer.WaitForReaders(1, timeout) &&
         impl_->reply_reader.WaitForWriters(1, Left(until));
}

std::optional<deformd::srv::Plan_Response> Client::Plan(const deformd::srv::Plan_Request& request,
                                                        milliseconds timeout) {
  const auto until = Clock::now() + timeout;
  eprosima::fastrtps::rtps::WriteParams params;
  if (!impl_->request_writer.Write(request, params)) {
    return std::nullopt;
  }
  const auto identity = params.sample_identity();
  while (auto reply = impl_->reply_reader.queue().PopFor(Left(until))) {
    if (reply->related_sample_identity == identity) {
      std::ostringstream replier;
      replier << reply->sample_identity.writer_guid().guidPrefix;
      impl_->last_replier = replier.str();
      return std::move(reply->data);
    }
    // A reply to another request (one that timed out earlier, or another client's): skip it.
    if (Left(until).count() == 0) {
      break;
    }
  }
  return std::nullopt;
}

std::optional<deformd::msg::ServiceStatus> Client::WaitForStatus(milliseconds timeout) {
  auto received = impl_->status_reader.queue().PopFor(timeout);
  if (!received) {
    return std::nullopt;
  }
  return std::move(received->data);
}

const std::string& Client::last_replier() const { return impl_->last_replier; }

std::uint64_t Client::services_lost() const { return impl_->status_reader.writers_lost(); }

bool Client::WaitForServiceLost(std::uint64_t seen, milliseconds timeout) {
  return impl_->status_reader.WaitForWriterLost(seen, timeout);
}

std::string Client::last_service_lost() const {
  if (impl_->status_reader.writers_lost() == 0) {
    return "";
  }
  std::ostringstream text;
  text << impl_->status_reader.last_writer_lost().guidPrefix;
  return text.str();
}

void Client::SubscribeTrajectory(std::size_t queue_capacity) {
  if (impl_->trajectory_reader) {
    return;
  }
  if (queue_capacity == 0) {
    throw std::invalid_argument("Client::SubscribeTrajectory: queue_capacity must be at least 1");
  }
  if (!impl_->trajectory_topic) {
    impl_->trajectory_topic.emplace(impl_->participant, kTrajectoryTopic);
  }
  impl_->trajectory_reader.emplace(*impl_->trajectory_topic,
                                   ReaderQos(kTrajectoryQos, impl_->qos, true), queue_capacity,
                                   QueueOverflow::kRefuseNew);
}

bool Client::WaitForTrajectoryWriters(int writers, milliseconds timeout) {
  return impl_->trajectory().WaitForWriters(writers, timeout);
}

std::optional<ReceivedChunk> Client::NextTrajectoryChunk(milliseconds timeout) {
  auto received = impl_->trajectory().queue().PopFor(timeout);
  if (!received) {
    return std::nullopt;
  }
  const auto& t = received->reception_timestamp;
  const auto since_epoch =
      std::chrono::seconds(t.seconds()) + std::chrono::nanoseconds(t.nanosec());
  return ReceivedChunk{
      std::move(received->data),
      std::chrono::system_clock::time_point(
          std::chrono::duration_cast<std::chrono::system_clock::duration>(since_epoch))};
}

std::size_t Client::trajectory_chunks_refused() const {
  return impl_->trajectory_reader ? impl_->trajectory_reader->queue().refused() : 0;
}

bool Client::PublishMap(const octomap_msgs::msg::Octomap& map, int readers, milliseconds timeout) {
  const auto until = Clock::now() + timeout;
  if (!impl_->map_writer) {
    impl_->map_writer.emplace(impl_->map_topic, kOctomapQos);
  }
  return impl_->map_writer->WaitForReaders(readers, timeout) && impl_->map_writer->Write(map) &&
         impl_->map_writer->WaitForAcknowledgments(Left(until));
}

}  // namespace deformd::service
