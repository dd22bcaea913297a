#include "deformd/service/request_layout.h"

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastcdr/exceptions/Exception.h>

#include <algorithm>
#include <cstring>
#include <exception>
#include <utility>

#include "deformd/srv/PlanPubSubTypes.h"

namespace deformd::service {
namespace {

using eprosima::fastcdr::Cdr;
using eprosima::fastcdr::FastBuffer;
using eprosima::fastrtps::rtps::SerializedPayload_t;

constexpr eprosima::fastrtps::rtps::VendorId_t kVendorEclipseCyclone = {0x01, 0x10};
constexpr std::size_t kEncapsulationSize = 4;

std::uint32_t MaxSize(const eprosima::fastdds::dds::TopicDataType& generated, std::size_t extra) {
  return static_cast<std::uint32_t>(generated.m_typeSize + extra);
}

// The request in `bytes` (encapsulation included) as a client of the layout before
// Plan_Request.quality sends it: every field up to seed, ending where quality would begin (seed
// ends 8-aligned, so no padding comes between). Read with that field as BEST, the value of a
// request that names none: decoded with four zero bytes appended, which must be exactly the
// bytes the decode consumes. @returns false when the bytes are not such a request.
bool DecodeWithoutQuality(const std::vector<std::uint8_t>& bytes, bool has_header,
                          deformd::srv::Plan_Request* out) {
  constexpr std::size_t kQualityBytes = 4;
  std::vector<char> copy(bytes.begin(), bytes.end());
  copy.resize(copy.size() + kQualityBytes, 0);
  FastBuffer buffer(copy.data(), copy.size());
  Cdr cdr(buffer, Cdr::DEFAULT_ENDIAN, Cdr::DDS_CDR);
  deformd::srv::Plan_Request request;
  try {
    cdr.read_encapsulation();
    if (has_header) {
      CycloneRequestHeader header;
      cdr >> header.guid >> header.seq;
    }
    request.deserialize(cdr);
  } catch (const std::exception&) {
    return false;
  }
  if (cdr.getSerializedDataLength() != copy.size()) return false;
  *out = std::move(request);
  return true;
}

}  // namespace

RequestLayout LayoutOfVendor(const eprosima::fastrtps::rtps::VendorId_t& vendor) {
  return vendor == kVendorEclipseCyclone ? RequestLayout::kCycloneHeader
                                         : RequestLayout::kSampleIdentity;
}

std::variant<DecodedPlanRequest, UndecodableRequest> DecodePlanRequest(
    const std::vector<std::uint8_t>& bytes, RequestLayout layout) {
  const bool has_header = layout == RequestLayout::kCycloneHeader;
  // XCDR1 plain CDR only: {0, 0} big endian, {0, 1} little endian.
  if (bytes.size() < kEncapsulationSize || bytes[0] != 0 || bytes[1] > 1) {
    UndecodableRequest u{"not CDR: the payload has no CDR encapsulation header", std::nullopt,
                         has_header};
    return u;
  }
  std::vector<char> copy(bytes.begin(), bytes.end());  // FastBuffer takes a mutable buffer.
  FastBuffer buffer(copy.data(), copy.size());
  Cdr cdr(buffer, Cdr::DEFAULT_ENDIAN, Cdr::DDS_CDR);
  DecodedPlanRequest decoded;
  try {
    cdr.read_encapsulation();
  } catch (const std::exception& e) {
    return UndecodableRequest{std::string("not CDR: ") + e.what(), std::nullopt, has_header};
  }
  if (has_header) {
    if (bytes.size() < kEncapsulationSize + kCycloneRequestHeaderSize) {
      return UndecodableRequest{
          "the rmw_cyclonedds_cpp request header (16 bytes: guid, sequence number) is cut short: "
          "the request has " +
              std::to_string(bytes.size() - kEncapsulationSize) + " bytes",
          std::nullopt, true};
    }
    CycloneRequestHeader header;
    cdr >> header.guid >> header.seq;
    if (header.seq <= 0) {
      return UndecodableRequest{"the rmw_cyclonedds_cpp request header has sequence number " +
                                    std::to_string(header.seq) + " (must be > 0)",
                                std::nullopt, true};
    }
    decoded.header = header;
  }
  try {
    decoded.request.deserialize(cdr);
  } catch (const std::exception&) {
    if (DecodeWithoutQuality(bytes, has_header, &decoded.request)) return decoded;
    return UndecodableRequest{
        std::string("the request does not decode as deformd/srv/Plan_Request (") +
            (has_header ? "after an rmw_cyclonedds_cpp request header"
                        : "rmw_fastrtps_cpp layout") +
            "): it ends too early",
        decoded.header, false};
  }
  return decoded;
}

// ---- SerializedPlanRequestType ----

SerializedPlanRequestType::SerializedPlanRequestType() {
  const deformd::srv::Plan_RequestPubSubType generated;
  setName(generated.getName());
  m_typeSize = MaxSize(generated, kCycloneRequestHeaderSize);
  m_isGetKeyDefined = false;
}

bool SerializedPlanRequestType::serialize(void* data, SerializedPayload_t* payload) {
  const auto* sample = static_cast<const SerializedPlanRequest*>(data);
  if (sample->bytes.size() < kEncapsulationSize || sample->bytes.size() > payload->max_size) {
    return false;
  }
  std::memcpy(payload->data, sample->bytes.data(), sample->bytes.size());
  payload->length = static_cast<std::uint32_t>(sample->bytes.size());
  payload->encapsulation = sample->bytes[1] == 0 ? CDR_BE : CDR_LE;
  return true;
}

bool SerializedPlanRequestType::deserialize(SerializedPayload_t* payload, void* data) {
  auto* sample = static_cast<SerializedPlanRequest*>(data);
  sample->bytes.assign(payload->data, payload->data + payload->length);
  return true;  // Judged by the service, which answers or counts what does not decode.
}

std::function<std::uint32_t()> SerializedPlanRequestType::getSerializedSizeProvider(void* data) {
  return [data] {
    return static_cast<std::uint32_t>(static_cast<SerializedPlanRequest*>(data)->bytes.size());
  };
}

void* SerializedPlanRequestType::createData() { return new SerializedPlanRequest(); }
void SerializedPlanRequestType::deleteData(void* data) {
  delete static_cast<SerializedPlanRequest*>(data);
}
bool SerializedPlanRequestType::getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) {
  return false;
}

// ---- PlanReplyOnWireType ----

PlanReplyOnWireType::PlanReplyOnWireType() {
  const deformd::srv::Plan_ResponsePubSubType generated;
  setName(generated.getName());
  m_typeSize = MaxSize(generated, kCycloneRequestHeaderSize);
  m_isGetKeyDefined = false;
}

bool PlanReplyOnWireType::serialize(void* data, SerializedPayload_t* payload) {
  auto* reply = static_cast<PlanReplyOnWire*>(data);
  FastBuffer buffer(reinterpret_cast<char*>(payload->data), payload->max_size);
  Cdr cdr(buffer, Cdr::DEFAULT_ENDIAN, Cdr::DDS_CDR);
  payload->encapsulation = cdr.endianness() == Cdr::BIG_ENDIANNESS ? CDR_BE : CDR_LE;
  try {
    cdr.serialize_encapsulation();
    if (reply->header) {
      cdr << reply->header->guid << reply->header->seq;
    }
    reply->response.serialize(cdr);
  } catch (const eprosima::fastcdr::exception::Exception&) {
    return false;
  }
  payload->length = static_cast<std::uint32_t>(cdr.getSerializedDataLength());
  return true;
}

bool PlanReplyOnWireType::deserialize(SerializedPayload_t* payload, void* data) {
  auto* reply = static_cast<PlanReplyOnWire*>(data);
  FastBuffer buffer(reinterpret_cast<char*>(payload->data), payload->length);
  Cdr cdr(buffer, Cdr::DEFAULT_ENDIAN, Cdr::DDS_CDR);
  try {
    cdr.read_encapsulation();
    reply->header.reset();
    reply->response.deserialize(cdr);
  } catch (const eprosima::fastcdr::exception::Exception&) {
    return false;
  }
  return true;
}

std::function<std::uint32_t()> PlanReplyOnWireType::getSerializedSizeProvider(void* data) {
  return [data] {
    const auto* reply = static_cast<const PlanReplyOnWire*>(data);
    // The header is two 8-byte values at offset 0: it shifts nothing in the alignment after it.
    return static_cast<std::uint32_t>(
        kEncapsulationSize + (reply->header ? kCycloneRequestHeaderSize : 0) +
        deformd::srv::Plan_Response::getCdrSerializedSize(reply->response));
  };
}

void* PlanReplyOnWireType::createData() { return new PlanReplyOnWire(); }
void PlanReplyOnWireType::deleteData(void* data) { delete static_cast<PlanReplyOnWire*>(data); }
bool PlanReplyOnWireType::getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) {
  return false;
}

}  // namespace deformd::service
