// The RAII entities and the queueing listener, within one process (ctest runs it once per
// profile): samples arrive in order with their writer's identity, a reply carries the identity of
// the request it answers, a full queue refuses or drops as asked, and a failed construction leaves
// no entity behind (if it did, the participant's destructor would abort the test process).
#include "deformd/service/dds_entities.h"

#include <gtest/gtest.h>

#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "deformd/service/dds_profiles.h"
#include "deformd/service/topics.h"
#include "deformd/srv/PlanPubSubTypes.h"
#include "domain_ids.h"
#include "profile_under_test.h"

namespace deformd::service {
namespace {

using deformd::srv::Plan_Request;
using deformd::srv::Plan_RequestPubSubType;
using deformd::srv::Plan_Response;
using deformd::srv::Plan_ResponsePubSubType;
using std::chrono::seconds;

constexpr seconds kSafety{30};  // Safety net only.

class DdsEntitiesTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { LoadProfiles(""); }

  std::uint32_t domain() const {
    return testing::DomainForProfile(testing::kDdsEntitiesUdp, testing::kDdsEntitiesShm);
  }
};

// Polls until `done()` or the safety net runs out.
template <typename F>
bool Eventually(F done) {
  const auto until = std::chrono::steady_clock::now() + kSafety;
  while (!done()) {
    if (std::chrono::steady_clock::now() > until) {
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

TEST_F(DdsEntitiesTest, SamplesArriveInOrderWithTheirWritersIdentity) {
  Participant participant(domain(), "entities test");
  Topic<Plan_RequestPubSubType> topic(participant, "rt/deformd_test/in_order");
  EXPECT_EQ(topic.type_name(), "deformd::srv::dds_::Plan_Request_");
  Reader<Plan_RequestPubSubType> reader(topic, EndpointQos{true, false, 0, false}, 16,
                                        QueueOverflow::kRefuseNew);
  Writer<Plan_RequestPubSubType> writer(topic, EndpointQos{true, false, 0, false});
  ASSERT_TRUE(writer.WaitForReaders(1, kSafety));
  for (std::uint64_t i = 1; i <= 5; ++i) {
    Plan_Request r;
    r.seed(i);
    ASSERT_TRUE(writer.Write(r));
  }
  for (std::uint64_t i = 1; i <= 5; ++i) {
    auto got = reader.queue().PopFor(kSafety);
    ASSERT_TRUE(got.has_value()) << "sample " << i << " missing";
    EXPECT_EQ(got->data.seed(), i);
    EXPECT_EQ(got->sample_identity.writer_guid(), writer.guid());
    EXPECT_EQ(got->sample_identity.sequence_number().to64long(), static_cast<std::int64_t>(i));
  }
}

// ROS 2 services over rmw_fastrtps: the reply is written with related_sample_identity set to the
// request's sample identity, and the client matches them on that.
TEST_F(DdsEntitiesTest, ReplyCarriesTheSampleIdentityOfItsRequest) {
  Participant participant(domain(), "service test");
  Topic<Plan_RequestPubSubType> request_topic(participant, kPlanRequestTopic);
  Topic<Plan_ResponsePubSubType> reply_topic(participant, kPlanReplyTopic);
  Reader<Plan_RequestPubSubType> server_in(request_topic, kServiceQos, 8,
                                           QueueOverflow::kRefuseNew);
  Writer<Plan_ResponsePubSubType> server_out(reply_topic, kServiceQos);
  Writer<Plan_RequestPubSubType> client_out(request_topic, kServiceQos);
  Reader<Plan_ResponsePubSubType> client_in(reply_topic, kServiceQos, 8, QueueOverflow::kRefuseNew);
  ASSERT_TRUE(client_out.WaitForReaders(1, kSafety));
  ASSERT_TRUE(server_out.WaitForReaders(1, kSafety));

  eprosima::fastrtps::rtps::WriteParams request_params;
  Plan_Request request;
  request.object_id("belt");
  ASSERT_TRUE(client_out.Write(request, request_params));
  EXPECT_EQ(request_params.sample_identity().writer_guid(), client_out.guid());

  auto got = server_in.queue().PopFor(kSafety);
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->sample_identity, request_params.sample_identity());

  eprosima::fastrtps::rtps::WriteParams reply_params;
  reply_params.related_sample_identity(got->sample_identity);
  Plan_Response reply;
  reply.status(deformd::srv::UNKNOWN_OBJECT);
  ASSERT_TRUE(server_out.Write(reply, reply_params));

  auto answer = client_in.queue().PopFor(kSafety);
  ASSERT_TRUE(answer.has_value());
  EXPECT_EQ(answer->related_sample_identity, request_params.sample_identity());
  EXPECT_EQ(answer->data.status(), deformd::srv::UNKNOWN_OBJECT);
}

TEST_F(DdsEntitiesTest, WriterKnowsWhichParticipantsReadersItIsMatchedWith) {
  // A service replies only once it knows the requester's reply reader: the writer tells the
  // readers of one participant from another's, and forgets a reader that is gone.
  Participant service(domain(), "entities test service");
  Participant client(domain(), "entities test client");
  Topic<Plan_ResponsePubSubType> service_topic(service, "rt/deformd_test/matched_readers");
  Topic<Plan_ResponsePubSubType> client_topic(client, "rt/deformd_test/matched_readers");
  Writer<Plan_ResponsePubSubType> writer(service_topic, kServiceQos);
  const auto client_prefix = client.get().guid().guidPrefix;
  const auto service_prefix = service.get().guid().guidPrefix;
  EXPECT_FALSE(writer.WaitForReaderOf(client_prefix, std::chrono::milliseconds(50)));
  {
    Reader<Plan_ResponsePubSubType> reader(client_topic, kServiceQos, 16,
                                           QueueOverflow::kRefuseNew);
    EXPECT_TRUE(writer.WaitForReaderOf(client_prefix, kSafety));
    EXPECT_FALSE(writer.WaitForReaderOf(service_prefix, std::chrono::milliseconds(50)));
  }
  EXPECT_TRUE(Eventually([&] { return writer.matched_readers() == 0; }));
  EXPECT_FALSE(writer.WaitForReaderOf(client_prefix, std::chrono::milliseconds(50)));
}

TEST_F(DdsEntitiesTest, FullQueueRefusesNewSamplesOrDropsTheOldest) {
  Participant participant(domain(), "queue test");
  Topic<Plan_RequestPubSubType> topic(participant, "rt/deformd_test/full_queue");
  Reader<Plan_RequestPubSubType> refusing(topic, EndpointQos{true, false, 0, false}, 2,
                                          QueueOverflow::kRefuseNew);
  Reader<Plan_RequestPubSubType> dropping(topic, EndpointQos{true, false, 0, false}, 2,
                                          QueueOverflow::kDropOldest);
  Writer<Plan_RequestPubSubType> writer(topic, EndpointQos{true, false, 0, false});
  ASSERT_TRUE(writer.WaitForReaders(2, kSafety));
  for (std::uint64_t i = 1; i <= 5; ++i) {
    Plan_Request r;
    r.seed(i);
    ASSERT_TRUE(writer.Write(r));
  }
  ASSERT_TRUE(Eventually([&] { return refusing.queue().refused() == 3; }));
  ASSERT_TRUE(Eventually([&] { return dropping.queue().dropped() == 3; }));
  EXPECT_EQ(refusing.queue().TryPop()->data.seed(), 1u);
  EXPECT_EQ(refusing.queue().TryPop()->data.seed(), 2u);
  EXPECT_EQ(dropping.queue().TryPop()->data.seed(), 4u);
  EXPECT_EQ(dropping.queue().TryPop()->data.seed(), 5u);
}

TEST_F(DdsEntitiesTest, SecondTopicOfTheSameNameIsRefusedWithItsName) {
  Participant participant(domain(), "topic test");
  Topic<Plan_RequestPubSubType> topic(participant, "rt/deformd_test/twice");
  try {
    Topic<Plan_RequestPubSubType> again(participant, "rt/deformd_test/twice");
    FAIL() << "a second topic of the same name was created";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              "Fast DDS could not create topic rt/deformd_test/twice of type "
              "deformd::srv::dds_::Plan_Request_ (a participant holds one topic per name)");
  }
}

// The writer's publisher (and the reader's subscriber) is created first; when the endpoint then
// fails (here: a topic of another participant, whose type this one never registered), it must go
// too. A leaked publisher or subscriber would make the participant's deletion fail at the end of
// this test, which aborts the process.
TEST_F(DdsEntitiesTest, FailedEndpointLeavesNoPublisherOrSubscriberBehind) {
  Participant participant(domain(), "half-way test");
  Participant other(domain(), "other participant");
  Topic<Plan_RequestPubSubType> foreign_topic(other, "rt/deformd_test/half_way");
  EXPECT_THROW(internal::MakeWriter(participant.get(), foreign_topic.get(), EndpointQos{}),
               std::runtime_error);
  EXPECT_THROW(internal::MakeReader(participant.get(), foreign_topic.get(), EndpointQos{}, nullptr),
               std::runtime_error);
}

// A writer matched before its first liveliness assertion is "unheard" for as long as asked, until
// a liveliness event names it or it unmatches: what keeps a standby from answering beside a
// primary it has not heard yet.
TEST(WriterLivelinessTest, AMatchedWriterIsUnheardUntilALivelinessEventNamesIt) {
  using eprosima::fastrtps::rtps::GUID_t;
  auto guid_of = [](std::uint8_t n) {
    GUID_t guid;
    guid.guidPrefix.value[0] = n;
    guid.entityId.value[3] = 0x03;
    return guid;
  };
  const GUID_t primary = guid_of(1), other = guid_of(2);
  internal::WriterLiveliness liveliness;
  auto match = [&](const GUID_t& guid, int change) {
    eprosima::fastdds::dds::SubscriptionMatchedStatus status;
    status.current_count_change = change;
    status.last_publication_handle = eprosima::fastrtps::rtps::InstanceHandle_t(guid);
    liveliness.RecordMatch(status);
  };
  const auto lease = std::chrono::seconds(1);
  match(primary, +1);
  match(other, +1);
  EXPECT_EQ(liveliness.unheard(lease), (std::vector<GUID_t>{primary, other}));
  EXPECT_TRUE(liveliness.unheard(std::chrono::seconds(0)).empty()) << "matched longer ago";
  EXPECT_TRUE(liveliness.alive().empty());

  eprosima::fastdds::dds::LivelinessChangedStatus alive;
  alive.alive_count_change = 1;
  alive.last_publication_handle = eprosima::fastrtps::rtps::InstanceHandle_t(primary);
  liveliness.Record(alive);
  EXPECT_EQ(liveliness.unheard(lease), std::vector<GUID_t>{other});
  EXPECT_EQ(liveliness.alive(), std::vector<GUID_t>{primary});

  match(other, -1);  // gone before it was heard
  EXPECT_TRUE(liveliness.unheard(lease).empty());
  match(primary, +1);  // matched again while known alive: heard already
  EXPECT_TRUE(liveliness.unheard(lease).empty());
}

}  // namespace
}  // namespace deformd::service
