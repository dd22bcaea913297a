#include "deformd/service/trajectory_streamer.h"

#include <atomic>
#include <condition_variable>
#include <iostream>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <utility>

#include "deformd/msg/TrajectoryChunkPubSubTypes.h"
#include "deformd/planner/check.h"
#include "deformd/service/actuator_trajectory.h"
#include "deformd/service/served_qos.h"
#include "deformd/service/topics.h"
#include "deformd/service/trajectory_stream.h"
#include "trajectory_msgs/msg/JointTrajectoryPubSubTypes.h"
#include "trajectory_msgs/msg/MultiDOFJointTrajectoryPubSubTypes.h"

namespace deformd::service {
namespace {

using Clock = std::chrono::steady_clock;
using JointTrajectoryType = trajectory_msgs::msg::JointTrajectoryPubSubType;
using ActuatorTrajectoryType = trajectory_msgs::msg::MultiDOFJointTrajectoryPubSubType;

// The writers of one object's own topics (ObjectRos2Outputs), with the QoS of
// rt/deformd/joint_trajectory.
struct ObjectWriters {
  ObjectWriters(Participant& participant, const ObjectConfig& object, const ServiceConfig& config)
      : outputs(object.ros2),
        joint_topic(participant, outputs.joint_trajectory_topic),
        actuator_topic(participant, outputs.actuator_trajectory_topic),
        joint_writer(joint_topic, ServedQos(kJointTrajectoryQos, config, true)),
        actuator_writer(actuator_topic, ServedQos(kJointTrajectoryQos, config, true)) {}

  const ObjectRos2Outputs outputs;
  Topic<JointTrajectoryType> joint_topic;
  Topic<ActuatorTrajectoryType> actuator_topic;
  Writer<JointTrajectoryType> joint_writer;
  Writer<ActuatorTrajectoryType> actuator_writer;
};

// One object's trajectories of one stream, built when it is queued.
struct ObjectMessages {
  ObjectWriters* writers = nullptr;
  trajectory_msgs::msg::JointTrajectory joint;
  trajectory_msgs::msg::MultiDOFJointTrajectory actuators;
};

struct Pending {
  std::unique_ptr<PreparedStream> stream;
  std::optional<ObjectMessages> object;
};

}  // namespace

struct TrajectoryStreamer::Impl : StreamSink {
  Impl(Participant& participant, const ServiceConfig& config)
      : chunk_topic(participant, kTrajectoryTopic),
        joint_topic(participant, kJointTrajectoryTopic),
        chunk_writer(chunk_topic, ServedQos(kTrajectoryQos, config, true)),
        joint_writer(joint_topic, ServedQos(kJointTrajectoryQos, config, true)) {
    max_streams = config.max_streams;
    for (const ObjectConfig& object : config.objects) {
      objects.emplace(object.id, std::make_unique<ObjectWriters>(participant, object, config));
    }
  }

  void SendChunk(const deformd::msg::TrajectoryChunk& chunk) override {
    // Counted before the write, so a controller that got a sample sees it in figures().
    samples_sent.fetch_add(chunk.samples().size(), std::memory_order_relaxed);
    if (chunk.sequence_number() == 0) {
      // A stream's first chunk: a heartbeat before it, for the reason in SendJointTrajectory (a
      // reader new since the last stream would otherwise drop this stream's first chunks).
      chunk_writer.SendHeartbeat();
    }
    if (!chunk_writer.Write(chunk)) {
      write_failures.fetch_add(1, std::memory_order_relaxed);
    }
  }
  void SendJointTrajectory(const trajectory_msgs::msg::JointTrajectory& trajectory) override {
    // A heartbeat first, so that no reader's first heartbeat comes after this trajectory. A
    // volatile Cyclone DDS reader of another vendor's writer takes the first heartbeat it sees
    // as its start: it treats every sample up to that heartbeat's last sequence number as gone,
    // even one it already holds (in part) but has not yet delivered. Fast DDS sends a reader one
    // heartbeat when it matches (lost when the reader's side has not yet matched the writer) and
    // afterwards only while samples are unacknowledged, so a controller that subscribed since
    // the last stream would otherwise see its first heartbeat after the trajectory and drop it.
    joint_writer.SendHeartbeat();
    if (!joint_writer.Write(trajectory)) {
      write_failures.fetch_add(1, std::memory_order_relaxed);
    }
  }
  // The object's own trajectories, right after the shared one (see SendJointTrajectory).
  void SendObjectTrajectories(ObjectMessages& m) {
    m.writers->joint_writer.SendHeartbeat();
    if (!m.writers->joint_writer.Write(m.joint)) {
      write_failures.fetch_add(1, std::memory_order_relaxed);
    }
    m.writers->actuator_writer.SendHeartbeat();
    if (!m.writers->actuator_writer.Write(m.actuators)) {
      write_failures.fetch_add(1, std::memory_order_relaxed);
    }
  }

  void Ended(const PreparedStream& stream, bool early) override {
    std::lock_guard<std::mutex> lock(mutex);
    // Every stream Start queued ends here exactly once (finished, replaced, stopped, cancelled).
    if (auto a = active.find(stream.client); a != active.end() && --a->second == 0) {
      active.erase(a);
    }
    if (!early) {
      return;
    }
    // Stopped (not replaced): the controller holds the last sample it got, so that is where the
    // client's last trajectory ended. A replaced stream's client already has a newer end.
    auto it = latest_trajectory.find(stream.client);
    if (it != latest_trajectory.end() && it->second == stream.trajectory_id) {
      last_end[stream.client] = stream.last_sent();
    }
  }

  // The streaming thread: adopts new streams, sends what is due, sleeps to the next due time
  // (an absolute time on the steady clock) or until Start/StopAll/shutdown wakes it.
  void Run() {
    std::vector<Pending> adopted;
    std::unique_lock<std::mutex> lock(mutex);
    std::uint64_t stops_seen = stop_requests;
    for (;;) {
      adopted.swap(pending);
      const bool stop = stop_requests != stops_seen;
      stops_seen = stop_requests;
      const bool quit = shutdown;
      lock.unlock();
      if (stop || quit) {
        schedule.EndAll(*this);
      }
      for (Pending& p : adopted) {
        if (p.stream->cancelled) {
          schedule.Cancel(*p.stream, *this);
        } else {
          schedule.Adopt(std::move(p.stream), *this);
          if (p.object) {
            SendObjectTrajectories(*p.object);
          }
        }
      }
      replaced.store(schedule.replaced(), std::memory_order_relaxed);
      adopted.clear();
      if (quit) {
        schedule.EndAll(*this);
        lock.lock();
        in_flight = 0;
        return;
      }
      schedule.SendDue(Clock::now(), *this);
      const auto due = schedule.NextDue();
      lock.lock();
      in_flight = static_cast<std::uint32_t>(schedule.in_flight());
      auto woken = [this, stops_seen] {
        return !pending.empty() || stop_requests != stops_seen || shutdown;
      };
      if (due) {
        wake.wait_until(lock, *due, woken);
      } else {
        wake.wait(lock, woken);
      }
    }
  }

  Topic<deformd::msg::TrajectoryChunkPubSubType> chunk_topic;
  Topic<trajectory_msgs::msg::JointTrajectoryPubSubType> joint_topic;
  Writer<deformd::msg::TrajectoryChunkPubSubType> chunk_writer;
  Writer<trajectory_msgs::msg::JointTrajectoryPubSubType> joint_writer;
  std::map<std::string, std::unique_ptr<ObjectWriters>> objects;  // By object id; fixed.
  std::atomic<std::uint64_t> write_failures{0};
  std::atomic<std::uint64_t> next_id{1};

  StreamSchedule schedule;  // The streaming thread's only.

  mutable std::mutex mutex;
  std::condition_variable wake;
  std::vector<Pending> pending;
  std::uint64_t stop_requests = 0;
  bool shutdown = false;
  std::map<std::string, planner::TrajectorySample> last_end;
  std::map<std::string, std::uint64_t> latest_trajectory;
  // Per client: streams queued and not yet ended, and places held by requests that plan.
  std::map<std::string, std::uint32_t> active;
  std::map<std::string, std::uint32_t> reserved;
  std::size_t max_streams = 0;
  std::uint64_t refused = 0;
  std::uint64_t started = 0;
  std::atomic<std::uint64_t> replaced{0};
  std::atomic<std::uint64_t> samples_sent{0};
  std::uint32_t in_flight = 0;

  std::thread thread;  // Last: started once everything it uses exists.
};

TrajectoryStreamer::TrajectoryStreamer(Participant& participant, const ServiceConfig& config)
    : impl_(std::make_unique<Impl>(participant, config)) {
  impl_->thread = std::thread([impl = impl_.get()] { impl->Run(); });
}

TrajectoryStreamer::~TrajectoryStreamer() {
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    impl_->shutdown = true;
  }
  impl_->wake.notify_all();
  if (impl_->thread.joinable()) {
    impl_->thread.join();
  }
  // Let matched controllers receive the final markers before the writers go.
  impl_->chunk_writer.WaitForAcknowledgments(std::chrono::milliseconds(500));
  impl_->joint_writer.WaitForAcknowledgments(std::chrono::milliseconds(500));
}

std::uint64_t TrajectoryStreamer::NextId() {
  return impl_->next_id.fetch_add(1, std::memory_order_relaxed);
}

void TrajectoryStreamer::Start(StreamRequest request) {
  // The stream's time base on the steady clock: as far from now as `start` is on the wall clock.
  const auto steady_now = Clock::now();
  const auto wall_now = std::chrono::system_clock::now();
  const auto start =
      steady_now + std::chrono::duration_cast<Clock::duration>(request.start - wall_now);
  auto prepared = PrepareStream(request, start);  // Throws std::invalid_argument on a bad request.
  Pending pending{std::move(prepared), std::nullopt};
  if (auto it = impl_->objects.find(request.object_id); it != impl_->objects.end()) {
    const ObjectRos2Outputs& outputs = it->second->outputs;
    ObjectMessages m;
    m.writers = it->second.get();
    m.joint = pending.stream->joint_trajectory;
    if (!outputs.joint_names.empty()) {
      DEFORMD_REQUIRE(outputs.joint_names.size() == m.joint.joint_names().size(),
                      "object '" + request.object_id + "': ros2.joint_names has " +
                          std::to_string(outputs.joint_names.size()) +
                          " names, its trajectory has " +
                          std::to_string(m.joint.joint_names().size()) + " joints");
      m.joint.joint_names(outputs.joint_names);
    }
    if (outputs.stamp_zero) {
      m.joint.header().stamp(builtin_interfaces::msg::Time());
    }
    m.actuators =
        ActuatorTrajectory(request.samples, outputs.actuator_names, m.joint.header().stamp());
    pending.object = std::move(m);
  }
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    // Adopted in order: one that a later Start replaces before it began still goes out as its
    // final marker alone, so every trajectory id handed to a client appears on the wire.
    impl_->pending.push_back(std::move(pending));
    impl_->last_end[request.client] = request.samples.back();
    impl_->latest_trajectory[request.client] = request.trajectory_id;
    ++impl_->active[request.client];
    ++impl_->started;
  }
  impl_->wake.notify_all();
}

StreamSlot::StreamSlot(TrajectoryStreamer* streamer, std::string client)
    : streamer_(streamer), client_(std::move(client)) {}

StreamSlot::StreamSlot(StreamSlot&& other) noexcept
    : streamer_(std::exchange(other.streamer_, nullptr)), client_(std::move(other.client_)) {}

StreamSlot::~StreamSlot() {
  if (streamer_ != nullptr) {
    streamer_->Release(client_);
  }
}

std::optional<StreamSlot> TrajectoryStreamer::Reserve(const std::string& client) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  if (impl_->active.count(client) == 0 && impl_->reserved.count(client) == 0) {
    std::size_t holders = impl_->active.size();
    for (const auto& [holder, n] : impl_->reserved) {
      holders += impl_->active.count(holder) == 0 ? 1 : 0;
    }
    if (holders >= impl_->max_streams) {
      ++impl_->refused;
      return std::nullopt;
    }
  }
  ++impl_->reserved[client];
  return StreamSlot(this, client);
}

void TrajectoryStreamer::Release(const std::string& client) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  if (auto it = impl_->reserved.find(client); it != impl_->reserved.end() && --it->second == 0) {
    impl_->reserved.erase(it);
  }
}

std::size_t TrajectoryStreamer::max_streams() const { return impl_->max_streams; }

void TrajectoryStreamer::StopAll() {
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    for (auto& p : impl_->pending) {
      p.stream->cancelled = true;  // Started before the stop: ends at once with its final marker.
    }
    ++impl_->stop_requests;
  }
  impl_->wake.notify_all();
}

std::optional<planner::TrajectorySample> TrajectoryStreamer::LastEnd(
    const std::string& client) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  auto it = impl_->last_end.find(client);
  if (it == impl_->last_end.end()) {
    return std::nullopt;
  }
  return it->second;
}

StreamerFigures TrajectoryStreamer::figures() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  StreamerFigures f;
  f.streams_started = impl_->started;
  f.streams_replaced = impl_->replaced.load(std::memory_order_relaxed);
  f.samples_sent = impl_->samples_sent.load(std::memory_order_relaxed);
  f.streams_in_flight = impl_->in_flight;
  f.streams_refused = impl_->refused;
  f.write_failures = impl_->write_failures.load(std::memory_order_relaxed);
  return f;
}

bool TrajectoryStreamer::WaitForSubscribers(int n, std::chrono::milliseconds timeout) const {
  return impl_->chunk_writer.WaitForReaders(n, timeout);
}

bool TrajectoryStreamer::WaitForJointTrajectorySubscribers(
    int n, std::chrono::milliseconds timeout) const {
  return impl_->joint_writer.WaitForReaders(n, timeout);
}

}  // namespace deformd::service
