// A DDS peer of another vendor, Eclipse Cyclone DDS (Debian's cyclonedds-dev, its C API), that
// talks to deformd the way ROS 2 nodes on rmw_cyclonedds_cpp do: it publishes an OctoMap on
// rt/octomap_binary, reads rt/deformd/joint_trajectory and rt/deformd/trajectory with readers made
// just before it asks for a plan, and sends plan requests in rmw_cyclonedds_cpp's layout (a 16-byte
// request header, the client's guid and sequence number, before the request; the reply echoes it).
//
// No IDL compiler: the types are hand-written topic descriptors (XCDR1, final structs, nested
// structs flattened) that match the IDL under idl/ field for field. Runs only with CYCLONEDDS_URI
// set (deploy/cyclonedds/loopback.xml): Cyclone's defaults multicast on every interface.
//
// Prints what it saw as `key=value` lines on stdout for the test that runs it; exit 0 when it did
// what it was asked, 1 on bad arguments or a Cyclone error, 2 when deformd did not answer in time.
#include <dds/dds.h>

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

// ---- C layouts of the wire types (what Cyclone's serializer reads and writes) ----

struct CTime {  // builtin_interfaces/Time, Duration
  std::int32_t sec;
  std::uint32_t nanosec;
};
struct CHeader {  // std_msgs/Header
  CTime stamp;
  char* frame_id;
};
struct COctomap {  // octomap_msgs/Octomap
  CHeader header;
  bool binary;
  char* id;
  double resolution;
  dds_sequence_t data;  // int8
};
struct CPose {  // geometry_msgs/Pose: Point, then Quaternion (x, y, z, w)
  double px, py, pz;
  double qx, qy, qz, qw;
};
struct CRequestHeader {  // rmw_cyclonedds_cpp's cdds_request_header_t
  std::uint64_t guid;
  std::int64_t seq;
};
struct CPlanRequest {  // cdds_request_header_t + deformd/srv/Plan_Request
  CRequestHeader header;
  char* object_id;
  bool start_from_last_trajectory;
  dds_sequence_t start_constraint;  // double
  CPose start_pose;
  dds_sequence_t goal_constraint;  // double
  CPose goal_pose;
  double deadline_s;
  double stream_rate_hz;
  double velocity_scaling;
  double acceleration_scaling;
  std::uint64_t seed;
  std::uint32_t quality;  // deformd/srv/PathQuality: BEST (0) here
};
struct CPlanResponse {  // cdds_request_header_t + deformd/srv/Plan_Response
  CRequestHeader header;
  std::uint32_t status;
  char* message;
  char* invalid_field;
  std::uint64_t map_version;
  double plan_time_s;
  std::uint32_t roadmap_nodes;
  std::uint32_t roadmap_edges;
  double trajectory_duration_s;
  std::uint32_t distinct_deformations;
  std::uint64_t trajectory_id;
};
struct CJointTrajectoryPoint {
  dds_sequence_t positions, velocities, accelerations, effort;  // double
  CTime time_from_start;
};
struct CJointTrajectory {
  CHeader header;
  dds_sequence_t joint_names;  // string
  dds_sequence_t points;       // CJointTrajectoryPoint
};
struct CPoint {  // geometry_msgs/Point
  double x, y, z;
};
struct CTrajectorySample {  // deformd/msg/TrajectorySample
  double time_from_start_s;
  dds_sequence_t constraint;  // double
  CPose object_pose, grasp1_pose, grasp2_pose;
  dds_sequence_t shape_points;  // CPoint
  std::uint8_t branch;
};
struct CTrajectoryChunk {  // deformd/msg/TrajectoryChunk
  CHeader header;
  char* object_id;
  std::uint64_t trajectory_id;
  std::uint32_t sequence_number;
  bool is_final;
  double rate_hz;
  dds_sequence_t samples;  // CTrajectorySample
};
/// A request cut short: `words` uint32 of payload and nothing else, for the malformed-header test.
struct CShortRequest {
  std::uint32_t words[4];
};

constexpr std::uint32_t kI32 = DDS_OP_ADR | DDS_OP_TYPE_4BY | DDS_OP_FLAG_SGN;
constexpr std::uint32_t kU32 = DDS_OP_ADR | DDS_OP_TYPE_4BY;
constexpr std::uint32_t kU64 = DDS_OP_ADR | DDS_OP_TYPE_8BY;
constexpr std::uint32_t kI64 = DDS_OP_ADR | DDS_OP_TYPE_8BY | DDS_OP_FLAG_SGN;
constexpr std::uint32_t kF64 = DDS_OP_ADR | DDS_OP_TYPE_8BY | DDS_OP_FLAG_FP;
constexpr std::uint32_t kStr = DDS_OP_ADR | DDS_OP_TYPE_STR;
constexpr std::uint32_t kBool = DDS_OP_ADR | DDS_OP_TYPE_BLN;
constexpr std::uint32_t kSeqF64 =
    DDS_OP_ADR | DDS_OP_TYPE_SEQ | DDS_OP_SUBTYPE_8BY | DDS_OP_FLAG_FP;
constexpr std::uint32_t kSeqI8 =
    DDS_OP_ADR | DDS_OP_TYPE_SEQ | DDS_OP_SUBTYPE_1BY | DDS_OP_FLAG_SGN;
constexpr std::uint32_t kSeqStr = DDS_OP_ADR | DDS_OP_TYPE_SEQ | DDS_OP_SUBTYPE_STR;
constexpr std::uint32_t kSeqStruct = DDS_OP_ADR | DDS_OP_TYPE_SEQ | DDS_OP_SUBTYPE_STU;

#define OFF(type, field) static_cast<std::uint32_t>(offsetof(type, field))
#define POSE_OPS(type, pose)                                                          \
  kF64, OFF(type, pose.px), kF64, OFF(type, pose.py), kF64, OFF(type, pose.pz), kF64, \
      OFF(type, pose.qx), kF64, OFF(type, pose.qy), kF64, OFF(type, pose.qz), kF64,   \
      OFF(type, pose.qw)

const std::uint32_t kOctomapOps[] = {kI32,      OFF(COctomap, header.stamp.sec),
                                     kU32,      OFF(COctomap, header.stamp.nanosec),
                                     kStr,      OFF(COctomap, header.frame_id),
                                     kBool,     OFF(COctomap, binary),
                                     kStr,      OFF(COctomap, id),
                                     kF64,      OFF(COctomap, resolution),
                                     kSeqI8,    OFF(COctomap, data),
                                     DDS_OP_RTS};

const std::uint32_t kPlanRequestOps[] = {kU64,
                                         OFF(CPlanRequest, header.guid),
                                         kI64,
                                         OFF(CPlanRequest, header.seq),
                                         kStr,
                                         OFF(CPlanRequest, object_id),
                                         kBool,
                                         OFF(CPlanRequest, start_from_last_trajectory),
                                         kSeqF64,
                                         OFF(CPlanRequest, start_constraint),
                                         POSE_OPS(CPlanRequest, start_pose),
                                         kSeqF64,
                                         OFF(CPlanRequest, goal_constraint),
                                         POSE_OPS(CPlanRequest, goal_pose),
                                         kF64,
                                         OFF(CPlanRequest, deadline_s),
                                         kF64,
                                         OFF(CPlanRequest, stream_rate_hz),
                                         kF64,
                                         OFF(CPlanRequest, velocity_scaling),
                                         kF64,
                                         OFF(CPlanRequest, acceleration_scaling),
                                         kU64,
                                         OFF(CPlanRequest, seed),
                                         kU32,
                                         OFF(CPlanRequest, quality),
                                         DDS_OP_RTS};

const std::uint32_t kPlanResponseOps[] = {kU64,      OFF(CPlanResponse, header.guid),
                                          kI64,      OFF(CPlanResponse, header.seq),
                                          kU32,      OFF(CPlanResponse, status),
                                          kStr,      OFF(CPlanResponse, message),
                                          kStr,      OFF(CPlanResponse, invalid_field),
                                          kU64,      OFF(CPlanResponse, map_version),
                                          kF64,      OFF(CPlanResponse, plan_time_s),
                                          kU32,      OFF(CPlanResponse, roadmap_nodes),
                                          kU32,      OFF(CPlanResponse, roadmap_edges),
                                          kF64,      OFF(CPlanResponse, trajectory_duration_s),
                                          kU32,      OFF(CPlanResponse, distinct_deformations),
                                          kU64,      OFF(CPlanResponse, trajectory_id),
                                          DDS_OP_RTS};

// A sequence of structs: [ADR SEQ STU][offset][element size][next-insn << 16 | elem-insn], where
// the element's ops follow (ending in RTS) and next-insn skips them.
constexpr std::uint32_t kPointOpsLength = 13;
const std::uint32_t kJointTrajectoryOps[] = {
    kI32, OFF(CJointTrajectory, header.stamp.sec), kU32,
    OFF(CJointTrajectory, header.stamp.nanosec), kStr, OFF(CJointTrajectory, header.frame_id),
    kSeqStr, OFF(CJointTrajectory, joint_names), kSeqStruct, OFF(CJointTrajectory, points),
    sizeof(CJointTrajectoryPoint), ((4u + kPointOpsLength) << 16) + 4u,
    // JointTrajectoryPoint
    kSeqF64, OFF(CJointTrajectoryPoint, positions), kSeqF64, OFF(CJointTrajectoryPoint, velocities),
    kSeqF64, OFF(CJointTrajectoryPoint, accelerations), kSeqF64, OFF(CJointTrajectoryPoint, effort),
    kI32, OFF(CJointTrajectoryPoint, time_from_start.sec), kU32,
    OFF(CJointTrajectoryPoint, time_from_start.nanosec), DDS_OP_RTS,
    // end of JointTrajectoryPoint
    DDS_OP_RTS};

constexpr std::uint32_t kU8 = DDS_OP_ADR | DDS_OP_TYPE_1BY;
constexpr std::uint32_t kPointOpsLength2 = 7;  // geometry_msgs/Point: 3 doubles and RTS
constexpr std::uint32_t kSampleOpsLength = 60;
const std::uint32_t kTrajectoryChunkOps[] = {
    kI32, OFF(CTrajectoryChunk, header.stamp.sec), kU32,
    OFF(CTrajectoryChunk, header.stamp.nanosec), kStr, OFF(CTrajectoryChunk, header.frame_id), kStr,
    OFF(CTrajectoryChunk, object_id), kU64, OFF(CTrajectoryChunk, trajectory_id), kU32,
    OFF(CTrajectoryChunk, sequence_number), kBool, OFF(CTrajectoryChunk, is_final), kF64,
    OFF(CTrajectoryChunk, rate_hz), kSeqStruct, OFF(CTrajectoryChunk, samples),
    sizeof(CTrajectorySample), ((4u + kSampleOpsLength) << 16) + 4u,
    // TrajectorySample
    kF64, OFF(CTrajectorySample, time_from_start_s), kSeqF64, OFF(CTrajectorySample, constraint),
    POSE_OPS(CTrajectorySample, object_pose), POSE_OPS(CTrajectorySample, grasp1_pose),
    POSE_OPS(CTrajectorySample, grasp2_pose), kSeqStruct, OFF(CTrajectorySample, shape_points),
    sizeof(CPoint), ((4u + kPointOpsLength2) << 16) + 4u, kF64, OFF(CPoint, x), kF64,
    OFF(CPoint, y), kF64, OFF(CPoint, z), DDS_OP_RTS, kU8, OFF(CTrajectorySample, branch),
    DDS_OP_RTS,
    // end of TrajectorySample
    DDS_OP_RTS};
static_assert(sizeof(kTrajectoryChunkOps) / sizeof(std::uint32_t) == 16 + 4 + kSampleOpsLength + 1,
              "TrajectorySample's ops are kSampleOpsLength words long");

const std::uint32_t kShortRequestOps[][9] = {
    {kU32, 0, DDS_OP_RTS},
    {kU32, 0, kU32, 4, DDS_OP_RTS},
    {kU32, 0, kU32, 4, kU32, 8, DDS_OP_RTS},
    {kU32, 0, kU32, 4, kU32, 8, kU32, 12, DDS_OP_RTS},
};

template <std::size_t N>
dds_topic_descriptor_t Descriptor(std::uint32_t size, const char* type_name,
                                  const std::uint32_t (&ops)[N]) {
  return dds_topic_descriptor_t{size,
                                8u,
                                0u,
                                0u,
                                type_name,
                                nullptr,
                                static_cast<std::uint32_t>(N),
                                ops,
                                "",
                                dds_type_meta_ser{nullptr, 0},
                                dds_type_meta_ser{nullptr, 0},
                                0u};
}

const dds_topic_descriptor_t kOctomapType =
    Descriptor(sizeof(COctomap), "octomap_msgs::msg::dds_::Octomap_", kOctomapOps);
const dds_topic_descriptor_t kPlanRequestType =
    Descriptor(sizeof(CPlanRequest), "deformd::srv::dds_::Plan_Request_", kPlanRequestOps);
const dds_topic_descriptor_t kPlanResponseType =
    Descriptor(sizeof(CPlanResponse), "deformd::srv::dds_::Plan_Response_", kPlanResponseOps);
const dds_topic_descriptor_t kTrajectoryChunkType = Descriptor(
    sizeof(CTrajectoryChunk), "deformd::msg::dds_::TrajectoryChunk_", kTrajectoryChunkOps);
const dds_topic_descriptor_t kJointTrajectoryType = Descriptor(
    sizeof(CJointTrajectory), "trajectory_msgs::msg::dds_::JointTrajectory_", kJointTrajectoryOps);

// ---- helpers ----

using Clock = std::chrono::steady_clock;

[[noreturn]] void Fail(const std::string& what, int code = 1) {
  std::cerr << "cyclone_peer: " << what << "\n";
  std::exit(code);
}

dds_entity_t Check(dds_entity_t e, const char* what) {
  if (e < 0) {
    Fail(std::string(what) + ": " + dds_strretcode(e));
  }
  return e;
}

/// RELIABLE, KEEP_LAST depth, XCDR1; TRANSIENT_LOCAL or VOLATILE.
dds_qos_t* Qos(bool transient_local, std::int32_t depth) {
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(10));
  dds_qset_durability(qos,
                      transient_local ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, depth);
  const dds_data_representation_id_t xcdr1 = DDS_DATA_REPRESENTATION_XCDR1;
  dds_qset_data_representation(qos, 1, &xcdr1);
  return qos;
}

dds_entity_t MakeWriter(dds_entity_t participant, const dds_topic_descriptor_t& type,
                        const char* topic_name, bool transient_local, std::int32_t depth) {
  const dds_entity_t topic =
      Check(dds_create_topic(participant, &type, topic_name, nullptr, nullptr), topic_name);
  dds_qos_t* qos = Qos(transient_local, depth);
  const dds_entity_t writer =
      Check(dds_create_writer(participant, topic, qos, nullptr), topic_name);
  dds_delete_qos(qos);
  return writer;
}

dds_entity_t MakeReader(dds_entity_t participant, const dds_topic_descriptor_t& type,
                        const char* topic_name, bool transient_local, std::int32_t depth) {
  const dds_entity_t topic =
      Check(dds_create_topic(participant, &type, topic_name, nullptr, nullptr), topic_name);
  dds_qos_t* qos = Qos(transient_local, depth);
  const dds_entity_t reader =
      Check(dds_create_reader(participant, topic, qos, nullptr), topic_name);
  dds_delete_qos(qos);
  return reader;
}

/// Polls `done` every 5 ms until it holds or `timeout` passes (a safety net, not a bound).
template <typename Done>
bool WaitFor(Done done, std::chrono::milliseconds timeout) {
  const auto until = Clock::now() + timeout;
  while (!done()) {
    if (Clock::now() >= until) {
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

bool WriterMatched(dds_entity_t writer) {
  dds_publication_matched_status_t s;
  return dds_get_publication_matched_status(writer, &s) == DDS_RETCODE_OK && s.current_count > 0;
}
bool ReaderMatched(dds_entity_t reader) {
  dds_subscription_matched_status_t s;
  return dds_get_subscription_matched_status(reader, &s) == DDS_RETCODE_OK && s.current_count > 0;
}

std::vector<double> ParseList(const std::string& text) {
  std::vector<double> values;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    values.push_back(std::stod(item));
  }
  return values;
}

CPose ParsePose(const std::string& text) {  // x,y,z,qw,qx,qy,qz
  const std::vector<double> v = ParseList(text);
  if (v.size() != 7) {
    Fail("a pose is x,y,z,qw,qx,qy,qz, got '" + text + "'");
  }
  return CPose{v[0], v[1], v[2], v[4], v[5], v[6], v[3]};
}

dds_sequence_t DoubleSequence(std::vector<double>& values) {
  return dds_sequence_t{static_cast<std::uint32_t>(values.size()),
                        static_cast<std::uint32_t>(values.size()),
                        reinterpret_cast<std::uint8_t*>(values.data()), false};
}

struct Options {
  std::uint32_t domain = 0;
  std::string command;
  std::map<std::string, std::string> values;
  std::string Get(const std::string& key) const {
    auto it = values.find(key);
    if (it == values.end()) {
      Fail("missing --" + key);
    }
    return it->second;
  }
  std::string Get(const std::string& key, const std::string& fallback) const {
    auto it = values.find(key);
    return it == values.end() ? fallback : it->second;
  }
};

Options Parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg.rfind("--", 0) == 0) {
      const auto eq = arg.find('=');
      if (eq == std::string::npos) {
        Fail("options are --key=value, got " + arg);
      }
      o.values[arg.substr(2, eq - 2)] = arg.substr(eq + 1);
    } else if (o.command.empty()) {
      o.command = arg;
    } else {
      Fail("unexpected argument " + arg);
    }
  }
  o.domain = static_cast<std::uint32_t>(std::stoul(o.Get("domain")));
  return o;
}

// ---- commands ----

/// map --file=<octomap binary stream> --resolution=<m>: publishes it once deformd's map reader is
/// matched and waits until it is acknowledged.
int PublishMap(dds_entity_t participant, const Options& o) {
  std::ifstream in(o.Get("file"), std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.empty()) {
    Fail("cannot read " + o.Get("file"));
  }
  const dds_entity_t writer = MakeWriter(participant, kOctomapType, "rt/octomap_binary", true, 1);
  if (!WaitFor([&] { return WriterMatched(writer); }, std::chrono::seconds(30))) {
    Fail("no reader of rt/octomap_binary", 2);
  }
  char frame[] = "map";
  char id[] = "OcTree";
  COctomap map{};
  map.header.frame_id = frame;
  map.binary = true;
  map.id = id;
  map.resolution = std::stod(o.Get("resolution"));
  map.data = dds_sequence_t{static_cast<std::uint32_t>(bytes.size()),
                            static_cast<std::uint32_t>(bytes.size()),
                            reinterpret_cast<std::uint8_t*>(bytes.data()), false};
  Check(dds_write(writer, &map), "write rt/octomap_binary");
  const bool acked = dds_wait_for_acks(writer, DDS_SECS(30)) == DDS_RETCODE_OK;
  std::cout << "map_bytes=" << bytes.size() << "\nmap_acked=" << acked << std::endl;
  return acked ? 0 : 2;
}

/// Waits for the reply whose header is `header`; prints it. @return false when none came.
bool AwaitReply(dds_entity_t reply_reader, const CRequestHeader& header,
                std::chrono::milliseconds timeout, std::uint64_t* trajectory_id = nullptr) {
  bool got = false;
  WaitFor(
      [&] {
        void* samples[1] = {nullptr};
        dds_sample_info_t info[1];
        while (dds_take(reply_reader, samples, info, 1, 1) > 0) {
          const auto* r = static_cast<const CPlanResponse*>(samples[0]);
          if (info[0].valid_data && r->header.guid == header.guid && r->header.seq == header.seq) {
            std::cout << "reply_header_match=1\nreply_status=" << r->status
                      << "\nreply_message=" << r->message
                      << "\nreply_invalid_field=" << r->invalid_field
                      << "\nreply_trajectory_id=" << r->trajectory_id
                      << "\nreply_trajectory_duration_s=" << r->trajectory_duration_s << std::endl;
            if (trajectory_id != nullptr) *trajectory_id = r->trajectory_id;
            got = true;
          } else if (info[0].valid_data) {
            std::cout << "reply_other_header=" << r->header.guid << ":" << r->header.seq
                      << std::endl;
          }
          dds_return_loan(reply_reader, samples, 1);
        }
        return got;
      },
      timeout);
  return got;
}

/// Waits until the service's request reader and reply writer are matched.
void AwaitService(dds_entity_t request_writer, dds_entity_t reply_reader) {
  if (!WaitFor([&] { return WriterMatched(request_writer) && ReaderMatched(reply_reader); },
               std::chrono::seconds(30))) {
    Fail("no deformd plan service on this domain", 2);
  }
}

/// Reads the chunks of trajectory `id` until its final one (or `timeout`); prints how many came,
/// the first sequence number, whether they were 0, 1, 2, ... without a gap, and whether the final
/// one came.
void ReadChunks(dds_entity_t chunk_reader, std::uint64_t id, std::chrono::milliseconds timeout) {
  std::uint32_t count = 0;
  std::int64_t first = -1;
  std::int64_t previous = -1;
  bool in_order = true;
  bool final_seen = false;
  std::uint32_t samples_total = 0;
  WaitFor(
      [&] {
        void* samples[1] = {nullptr};
        dds_sample_info_t info[1];
        while (!final_seen && dds_take(chunk_reader, samples, info, 1, 1) > 0) {
          const auto* c = static_cast<const CTrajectoryChunk*>(samples[0]);
          if (info[0].valid_data && c->trajectory_id == id) {
            if (first < 0) first = c->sequence_number;
            in_order = in_order && static_cast<std::int64_t>(c->sequence_number) == previous + 1;
            previous = c->sequence_number;
            ++count;
            samples_total += c->samples._length;
            final_seen = c->is_final;
          }
          dds_return_loan(chunk_reader, samples, 1);
        }
        return final_seen;
      },
      timeout);
  std::cout << "chunks_received=" << count << "\nchunks_first_sequence=" << first
            << "\nchunks_in_order_from_zero=" << (in_order && first == 0)
            << "\nchunks_samples=" << samples_total << "\nchunks_final=" << final_seen << std::endl;
}

/// plan --object= --start= --start-pose= --goal= --goal-pose= --deadline= --rate= --seed=
/// [--seq=]: makes a fresh reader of rt/deformd/joint_trajectory, asks for the plan in
/// rmw_cyclonedds_cpp's layout, prints the reply and the first JointTrajectory that arrives.
int Plan(dds_entity_t participant, const Options& o) {
  const dds_entity_t trajectory_reader =
      MakeReader(participant, kJointTrajectoryType, "rt/deformd/joint_trajectory", false, 10);
  // deformd's own chunks, as fresh as the JointTrajectory reader; deep enough to keep a stream.
  const dds_entity_t chunk_reader =
      MakeReader(participant, kTrajectoryChunkType, "rt/deformd/trajectory", false, 100000);
  const dds_entity_t request_writer =
      MakeWriter(participant, kPlanRequestType, "rq/deformd/planRequest", false, 10);
  const dds_entity_t reply_reader =
      MakeReader(participant, kPlanResponseType, "rr/deformd/planReply", false, 10);
  if (!WaitFor([&] { return ReaderMatched(trajectory_reader) && ReaderMatched(chunk_reader); },
               std::chrono::seconds(30))) {
    Fail("no writer of rt/deformd/joint_trajectory or rt/deformd/trajectory", 2);
  }
  AwaitService(request_writer, reply_reader);

  std::string object = o.Get("object");
  std::vector<double> start = ParseList(o.Get("start"));
  std::vector<double> goal = ParseList(o.Get("goal"));
  CPlanRequest request{};
  // As rmw_cyclonedds_cpp: the request writer's instance handle and a per-process counter.
  Check(dds_get_instance_handle(request_writer, &request.header.guid), "instance handle");
  request.header.seq = std::stoll(o.Get("seq", "1"));
  request.object_id = object.data();
  request.start_constraint = DoubleSequence(start);
  request.start_pose = ParsePose(o.Get("start-pose"));
  request.goal_constraint = DoubleSequence(goal);
  request.goal_pose = ParsePose(o.Get("goal-pose"));
  request.deadline_s = std::stod(o.Get("deadline"));
  request.stream_rate_hz = std::stod(o.Get("rate"));
  request.velocity_scaling = 1.0;
  request.acceleration_scaling = 1.0;
  request.seed = std::stoull(o.Get("seed", "0"));
  Check(dds_write(request_writer, &request), "write rq/deformd/planRequest");
  std::uint64_t reply_trajectory_id = 0;
  if (!AwaitReply(reply_reader, request.header, std::chrono::seconds(120), &reply_trajectory_id)) {
    Fail("no reply to the plan request", 2);
  }

  bool got = false;
  WaitFor(
      [&] {
        void* samples[1] = {nullptr};
        dds_sample_info_t info[1];
        if (dds_take(trajectory_reader, samples, info, 1, 1) > 0) {
          const auto* t = static_cast<const CJointTrajectory*>(samples[0]);
          if (info[0].valid_data) {
            const auto* points = reinterpret_cast<const CJointTrajectoryPoint*>(t->points._buffer);
            const auto* names = reinterpret_cast<char* const*>(t->joint_names._buffer);
            std::cout << "trajectory_frame_id=" << t->header.frame_id
                      << "\ntrajectory_points=" << t->points._length << "\ntrajectory_joints=";
            for (std::uint32_t i = 0; i < t->joint_names._length; ++i) {
              std::cout << (i ? "," : "") << names[i];
            }
            std::cout << "\n";
            if (t->points._length > 0) {
              const CTime& last = points[t->points._length - 1].time_from_start;
              std::cout << "trajectory_last_time_ns="
                        << static_cast<std::int64_t>(last.sec) * 1000000000 + last.nanosec << "\n";
            }
            std::cout.flush();
            got = true;
          }
          dds_return_loan(trajectory_reader, samples, 1);
        }
        return got;
      },
      std::chrono::milliseconds(std::stoi(o.Get("trajectory-wait-ms", "10000"))));
  std::cout << "trajectory_received=" << got << std::endl;
  ReadChunks(chunk_reader, reply_trajectory_id,
             std::chrono::milliseconds(std::stoi(o.Get("chunk-wait-ms", "60000"))));
  return 0;
}

/// short-request --words=<0..4> [--reply-wait-ms=]: a request of only `words` uint32 (16 bytes
/// would be a header with nothing after it), under Plan_Request's type name; prints a reply to
/// the header those words make, if one comes.
int ShortRequest(dds_entity_t participant, const Options& o) {
  const int words = std::stoi(o.Get("words"));
  if (words < 1 || words > 4) {
    Fail("--words must be 1..4");
  }
  static const dds_topic_descriptor_t type[] = {
      Descriptor(4, "deformd::srv::dds_::Plan_Request_", kShortRequestOps[0]),
      Descriptor(8, "deformd::srv::dds_::Plan_Request_", kShortRequestOps[1]),
      Descriptor(12, "deformd::srv::dds_::Plan_Request_", kShortRequestOps[2]),
      Descriptor(16, "deformd::srv::dds_::Plan_Request_", kShortRequestOps[3]),
  };
  const dds_entity_t request_writer =
      MakeWriter(participant, type[words - 1], "rq/deformd/planRequest", false, 10);
  const dds_entity_t reply_reader =
      MakeReader(participant, kPlanResponseType, "rr/deformd/planReply", false, 10);
  AwaitService(request_writer, reply_reader);
  CShortRequest request{{0x01020304u, 0x05060708u, 7u, 0u}};
  Check(dds_write(request_writer, &request), "write rq/deformd/planRequest");
  CRequestHeader header{};
  std::memcpy(&header, request.words, sizeof(header));
  const bool replied = AwaitReply(
      reply_reader, header, std::chrono::milliseconds(std::stoi(o.Get("reply-wait-ms", "3000"))));
  dds_wait_for_acks(request_writer, DDS_SECS(5));
  std::cout << "replied=" << replied << std::endl;
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const char* uri = std::getenv("CYCLONEDDS_URI");
  if (uri == nullptr || *uri == '\0') {
    Fail(
        "set CYCLONEDDS_URI to deploy/cyclonedds/loopback.xml (Cyclone's defaults multicast on "
        "every interface)");
  }
  const Options o = Parse(argc, argv);
  const dds_entity_t participant =
      Check(dds_create_participant(static_cast<dds_domainid_t>(o.domain), nullptr, nullptr),
            "participant");
  int rc = 1;
  if (o.command == "map") {
    rc = PublishMap(participant, o);
  } else if (o.command == "plan") {
    rc = Plan(participant, o);
  } else if (o.command == "short-request") {
    rc = ShortRequest(participant, o);
  } else {
    std::cerr << "cyclone_peer: commands: map, plan, short-request\n";
  }
  dds_delete(participant);
  return rc;
}
