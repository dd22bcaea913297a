// The two ways ROS 2 middlewares lay out a service request on the wire, so that deformd answers
// clients of either: rmw_fastrtps_cpp sends the bare request and matches the reply by the DDS
// sample identity (related_sample_identity); rmw_cyclonedds_cpp puts a 16-byte header (its
// cdds_request_header_t: the client's 64-bit guid, then a 64-bit sequence number, in the stream's
// byte order) before the request and matches the reply by the same header before the reply.
// The plan endpoints carry serialized bytes (these TopicDataTypes, registered under the ROS 2
// type names) and the service decodes each request in the layout of the vendor that sent it.
#pragma once

#include <cstdint>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/rtps/common/VendorId_t.hpp>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "deformd/srv/Plan.h"

namespace deformd::service {

/// rmw_cyclonedds_cpp's request header (cdds_request_header_t).
struct CycloneRequestHeader {
  std::uint64_t guid = 0;
  std::int64_t seq = 0;
};
inline constexpr std::size_t kCycloneRequestHeaderSize = 16;

/// Which layout a request came in, and so which its reply goes out in.
enum class RequestLayout { kSampleIdentity, kCycloneHeader };

/// The layout that a request writer of DDS vendor `vendor` uses: the header for Eclipse Cyclone
/// DDS (vendor id 1.16), the sample identity for every other.
RequestLayout LayoutOfVendor(const eprosima::fastrtps::rtps::VendorId_t& vendor);

/// A request as it arrived: the serialized payload, encapsulation included.
struct SerializedPlanRequest {
  std::vector<std::uint8_t> bytes;
};

/// A request decoded in its layout.
struct DecodedPlanRequest {
  deformd::srv::Plan_Request request;
  std::optional<CycloneRequestHeader> header;  // kCycloneHeader only
};
/// Why a request could not be decoded. `header` is set when the layout's header was read (so a
/// reply can still be matched by the client); `header_malformed` when the layout has a header and
/// it could not be read (no reply can reach the client).
struct UndecodableRequest {
  std::string why;
  std::optional<CycloneRequestHeader> header;
  bool header_malformed = false;
};

/// Decodes `bytes` as a Plan_Request in `layout` (CDR, either byte order). A request of the
/// layout before Plan_Request.quality (an older client's: every field up to seed, nothing after)
/// is read with quality BEST, as a request that names none. Never throws.
std::variant<DecodedPlanRequest, UndecodableRequest> DecodePlanRequest(
    const std::vector<std::uint8_t>& bytes, RequestLayout layout);

/// A reply and the header that goes before it (the request's, for kCycloneHeader).
struct PlanReplyOnWire {
  deformd::srv::Plan_Response response;
  std::optional<CycloneRequestHeader> header;
};

/// deformd::srv::dds_::Plan_Request_ as bytes: deserialize keeps the payload as it came.
class SerializedPlanRequestType : public eprosima::fastdds::dds::TopicDataType {
 public:
  using type = SerializedPlanRequest;
  SerializedPlanRequestType();
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override;
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override;
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override;
  void* createData() override;
  void deleteData(void* data) override;
  bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle,
              bool force_md5) override;
};

/// deformd::srv::dds_::Plan_Response_, written with the request's header before it when it has
/// one. deserialize reads the bare layout.
class PlanReplyOnWireType : public eprosima::fastdds::dds::TopicDataType {
 public:
  using type = PlanReplyOnWire;
  PlanReplyOnWireType();
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override;
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override;
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override;
  void* createData() override;
  void deleteData(void* data) override;
  bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle,
              bool force_md5) override;
};

}  // namespace deformd::service
