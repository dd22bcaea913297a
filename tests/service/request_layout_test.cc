// A plan request decoded in either layout (rmw_fastrtps_cpp's bare request, rmw_cyclonedds_cpp's
// header first): the path quality reads back as sent, and a request of the layout before that
// field (an older client's, ending after seed) is read as BEST, as a request that names none;
// one cut anywhere else does not decode.
#include "deformd/service/request_layout.h"

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace deformd::service {
namespace {

using eprosima::fastcdr::Cdr;
using eprosima::fastcdr::FastBuffer;

deformd::srv::Plan_Request Request(deformd::srv::PathQuality quality) {
  deformd::srv::Plan_Request r;
  r.object_id("paper-steel-plate");
  r.start_constraint({0.5});
  r.goal_constraint({0.45});
  r.deadline_s(2.0);
  r.stream_rate_hz(100.0);
  r.velocity_scaling(1.0);
  r.acceleration_scaling(1.0);
  r.seed(42);
  r.quality(quality);
  return r;
}

// The request's CDR bytes, encapsulation first, after a Cyclone request header when given.
std::vector<std::uint8_t> Bytes(const deformd::srv::Plan_Request& r,
                                const std::optional<CycloneRequestHeader>& header = {}) {
  std::vector<char> buffer(4096);
  FastBuffer fast(buffer.data(), buffer.size());
  Cdr cdr(fast, Cdr::DEFAULT_ENDIAN, Cdr::DDS_CDR);
  cdr.serialize_encapsulation();
  if (header) cdr << header->guid << header->seq;
  r.serialize(cdr);
  return std::vector<std::uint8_t>(
      buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(cdr.getSerializedDataLength()));
}

std::vector<std::uint8_t> WithoutLast(std::vector<std::uint8_t> bytes, std::size_t n) {
  bytes.resize(bytes.size() - n);
  return bytes;
}

TEST(RequestLayout, TheQualityReadsBackAsSentInBothLayouts) {
  for (auto quality : {deformd::srv::BEST, deformd::srv::FIRST}) {
    const auto bare = DecodePlanRequest(Bytes(Request(quality)), RequestLayout::kSampleIdentity);
    ASSERT_TRUE(std::holds_alternative<DecodedPlanRequest>(bare))
        << std::get<UndecodableRequest>(bare).why;
    EXPECT_EQ(std::get<DecodedPlanRequest>(bare).request, Request(quality));
    const CycloneRequestHeader header{0x0102030405060708u, 7};
    const auto cyclone =
        DecodePlanRequest(Bytes(Request(quality), header), RequestLayout::kCycloneHeader);
    ASSERT_TRUE(std::holds_alternative<DecodedPlanRequest>(cyclone))
        << std::get<UndecodableRequest>(cyclone).why;
    EXPECT_EQ(std::get<DecodedPlanRequest>(cyclone).request, Request(quality));
    EXPECT_EQ(std::get<DecodedPlanRequest>(cyclone).header->seq, 7);
  }
}

TEST(RequestLayout, ARequestOfTheLayoutBeforeTheQualityIsReadAsBest) {
  // The quality, a uint32, is the last 4 bytes: without them, the previous layout.
  const auto bare = DecodePlanRequest(WithoutLast(Bytes(Request(deformd::srv::FIRST)), 4),
                                      RequestLayout::kSampleIdentity);
  ASSERT_TRUE(std::holds_alternative<DecodedPlanRequest>(bare))
      << std::get<UndecodableRequest>(bare).why;
  EXPECT_EQ(std::get<DecodedPlanRequest>(bare).request, Request(deformd::srv::BEST));
  const auto cyclone = DecodePlanRequest(
      WithoutLast(Bytes(Request(deformd::srv::FIRST), CycloneRequestHeader{1, 2}), 4),
      RequestLayout::kCycloneHeader);
  ASSERT_TRUE(std::holds_alternative<DecodedPlanRequest>(cyclone))
      << std::get<UndecodableRequest>(cyclone).why;
  EXPECT_EQ(std::get<DecodedPlanRequest>(cyclone).request, Request(deformd::srv::BEST));
}

TEST(RequestLayout, ARequestCutAnywhereElseDoesNotDecode) {
  const std::vector<std::uint8_t> whole = Bytes(Request(deformd::srv::BEST));
  for (std::size_t cut : {1u, 2u, 3u, 5u, 8u, 12u, 16u}) {
    SCOPED_TRACE(cut);
    const auto r = DecodePlanRequest(WithoutLast(whole, cut), RequestLayout::kSampleIdentity);
    ASSERT_TRUE(std::holds_alternative<UndecodableRequest>(r));
    EXPECT_EQ(std::get<UndecodableRequest>(r).why,
              "the request does not decode as deformd/srv/Plan_Request (rmw_fastrtps_cpp "
              "layout): it ends too early");
  }
}

}  // namespace
}  // namespace deformd::service
