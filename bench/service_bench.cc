// service_bench: what deformd's DDS layer adds, each figure beside a plain Fast DDS ping-pong of
// the same message measured in the same run (DESIGN.md §7):
//   reply latency beyond planning time: a Client asks a PlanService whose PlanFunction returns at
//     once; the round trip is all transport, checks, queues and threads (p50, p99); and the same
//     under DDS Security, with a keystore deploy/keystore.sh makes for the run;
//   streaming jitter at 500 Hz: a TrajectoryStreamer streams one sample per chunk; a controller
//     measures each arrival against its schedule (header stamp + time_from_start), beside a plain
//     writer that sleeps to the same schedule and writes the same chunk.
// A plain program with a table (distributions, not Google Benchmark's means). Short and bounded:
//   service_bench [--profile FILE] [--requests N] [--stream-seconds S] [--json]
// Loopback profiles only (deploy/fastdds/); domains 80-84 (tests/support/domain_ids.h).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "child_process.h"
#include "deformd/msg/TrajectoryChunkPubSubTypes.h"
#include "deformd/service/client.h"
#include "deformd/service/config.h"
#include "deformd/service/dds_entities.h"
#include "deformd/service/dds_profiles.h"
#include "deformd/service/log.h"
#include "deformd/service/plan_service.h"
#include "deformd/service/topics.h"
#include "deformd/service/trajectory_capture.h"
#include "deformd/service/trajectory_stream.h"
#include "deformd/service/trajectory_streamer.h"
#include "deformd/srv/PlanPubSubTypes.h"
#include "domain_ids.h"
#include "stream_requests.h"

namespace deformd::service {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

constexpr milliseconds kSafety{10000};
constexpr double kStreamRateHz = 500.0;

struct Stats {
  double p50_ms = 0, p99_ms = 0, max_ms = 0;
  std::size_t n = 0;
};

Stats Summarise(const std::vector<double>& seconds) {
  Stats s;
  s.n = seconds.size();
  s.p50_ms = 1e3 * Percentile(seconds, 0.5);
  s.p99_ms = 1e3 * Percentile(seconds, 0.99);
  s.max_ms = seconds.empty() ? 0.0 : 1e3 * *std::max_element(seconds.begin(), seconds.end());
  return s;
}

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

ServiceConfig BenchConfig() {
  return ParseServiceConfig(
      "dds: {domain_id: 80, profile: ../fastdds/udp_loopback.xml}\n"
      "objects:\n"
      "  - {id: plate, object_file: ../objects/paper-steel-plate.yaml, library: /tmp/p.dlib}\n"
      "workspace: {min: [-1, -1, 0], max: [1, 1, 1.5]}\n"
      "workers: 1\n",
      DEFORMD_SOURCE_DIR "/deploy/config");
}

deformd::srv::Plan_Request BenchRequest() {
  deformd::srv::Plan_Request r;
  r.object_id("plate");
  r.start_constraint({0.5});
  r.start_pose().position().z(0.5);
  r.start_pose().orientation().w(1.0);
  r.goal_constraint({0.4});
  r.goal_pose().position().z(0.5);
  r.goal_pose().orientation().w(1.0);
  r.deadline_s(1.0);
  r.stream_rate_hz(100.0);
  r.velocity_scaling(1.0);
  r.acceleration_scaling(1.0);
  return r;
}

// Reply latency through PlanService and Client, the planner returning at once; under DDS
// Security when `keystore` is given (deformd in its /deformd enclave, the client in /client).
std::vector<double> ReplyLatency(int requests, const std::string& keystore = "") {
  const ServiceConfig config = BenchConfig();
  SecurityOptions server_security, client_security;
  if (!keystore.empty()) {
    server_security.keystore = client_security.keystore = keystore;
    server_security.enclave = "/deformd";
    client_security.enclave = "/client";
  }
  const std::uint32_t domain =
      keystore.empty() ? testing::kBenchReplyLatency : testing::kBenchReplyLatencySecure;
  Participant server(domain, "bench plan service", server_security);
  PlanService service(server, config, [](const ValidatedPlanRequest&, const PlanContext&) {
    PlanOutcome o;
    o.status = deformd::srv::SOLVED;
    o.message = "solved";
    return o;
  });
  Client client("", domain, client_security);
  if (!client.WaitForService(kSafety)) throw std::runtime_error("no plan service matched");
  const auto request = BenchRequest();
  for (int i = 0; i < 20; ++i) client.Plan(request, kSafety);  // Warm-up.
  std::vector<double> rtt;
  for (int i = 0; i < requests; ++i) {
    const auto t0 = Clock::now();
    auto reply = client.Plan(request, kSafety);
    const auto t1 = Clock::now();
    if (!reply || reply->status() != deformd::srv::SOLVED) {
      throw std::runtime_error("a bench request was not answered SOLVED");
    }
    rtt.push_back(Seconds(t1 - t0));
  }
  return rtt;
}

// A plain Fast DDS ping-pong: the echo side writes `Pong` from its listener callback (the least
// work a reply can take); the pinging side waits on a condition variable its listener signals.
template <typename PingType, typename PongType>
class PingPong {
 public:
  using Ping = typename PingType::type;
  using Pong = typename PongType::type;

  PingPong(std::uint32_t domain, const std::string& name)
      : echo_participant_(domain, "bench echo"),
        ping_participant_(domain, "bench ping"),
        echo_ping_topic_(echo_participant_, "bench/" + name + "/ping"),
        echo_pong_topic_(echo_participant_, "bench/" + name + "/pong"),
        ping_topic_(ping_participant_, "bench/" + name + "/ping"),
        pong_topic_(ping_participant_, "bench/" + name + "/pong"),
        echo_writer_(echo_pong_topic_, kServiceQos),
        ping_writer_(ping_topic_, kServiceQos),
        echo_listener_(*this),
        pong_listener_(*this) {
    auto [s1, r1] = internal::MakeReader(echo_participant_.get(), echo_ping_topic_.get(),
                                         kServiceQos, &echo_listener_);
    echo_subscriber_ = std::move(s1);
    echo_reader_ = std::move(r1);
    auto [s2, r2] = internal::MakeReader(ping_participant_.get(), pong_topic_.get(), kServiceQos,
                                         &pong_listener_);
    pong_subscriber_ = std::move(s2);
    pong_reader_ = std::move(r2);
    if (!ping_writer_.WaitForReaders(1, kSafety) || !echo_writer_.WaitForReaders(1, kSafety)) {
      throw std::runtime_error(
          "ping-pong endpoints did not match (ping writer: " +
          std::to_string(ping_writer_.matched_readers()) +
          " readers, echo writer: " + std::to_string(echo_writer_.matched_readers()) + ")");
    }
  }
  ~PingPong() {
    pong_reader_.reset();
    pong_subscriber_.reset();
    echo_reader_.reset();
    echo_subscriber_.reset();
  }

  /// Round trips of `ping`, echoed as `pong`, s.
  std::vector<double> Run(const Ping& ping, const Pong& pong, int n) {
    pong_ = pong;
    std::vector<double> rtt;
    for (int i = -20; i < n; ++i) {  // 20 warm-up round trips.
      std::unique_lock<std::mutex> lock(mutex_);
      const std::uint64_t before = pongs_;
      const auto t0 = Clock::now();
      lock.unlock();
      ping_writer_.Write(ping);
      lock.lock();
      if (!cv_.wait_for(lock, kSafety, [&] { return pongs_ > before; })) {
        throw std::runtime_error("a ping got no pong");
      }
      const auto t1 = Clock::now();
      if (i >= 0) rtt.push_back(Seconds(t1 - t0));
    }
    return rtt;
  }

 private:
  struct EchoListener : eprosima::fastdds::dds::DataReaderListener {
    explicit EchoListener(PingPong& p) : self(p) {}
    void on_data_available(eprosima::fastdds::dds::DataReader* reader) override {
      eprosima::fastdds::dds::SampleInfo info;
      while (reader->take_next_sample(&ping, &info) ==
             eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        if (info.valid_data) self.echo_writer_.Write(self.pong_);
      }
    }
    PingPong& self;
    Ping ping;
  };
  struct PongListener : eprosima::fastdds::dds::DataReaderListener {
    explicit PongListener(PingPong& p) : self(p) {}
    void on_data_available(eprosima::fastdds::dds::DataReader* reader) override {
      eprosima::fastdds::dds::SampleInfo info;
      while (reader->take_next_sample(&pong, &info) ==
             eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        {
          std::lock_guard<std::mutex> lock(self.mutex_);
          ++self.pongs_;
        }
        self.cv_.notify_one();
      }
    }
    PingPong& self;
    Pong pong;
  };

  Participant echo_participant_;
  Participant ping_participant_;
  Topic<PingType> echo_ping_topic_;
  Topic<PongType> echo_pong_topic_;
  Topic<PingType> ping_topic_;
  Topic<PongType> pong_topic_;
  Writer<PongType> echo_writer_;
  Writer<PingType> ping_writer_;
  EchoListener echo_listener_;
  PongListener pong_listener_;
  internal::SubscriberPtr echo_subscriber_;
  internal::DataReaderPtr echo_reader_;
  internal::SubscriberPtr pong_subscriber_;
  internal::DataReaderPtr pong_reader_;
  Pong pong_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::uint64_t pongs_ = 0;
};

StreamRequest BenchStream(double seconds) {
  testing::LinearMotion motion;
  motion.dm = -0.0001;
  return testing::LinearStream("bench", 1, static_cast<int>(seconds * kStreamRateHz) + 1,
                               kStreamRateHz, std::chrono::system_clock::now() + milliseconds(100),
                               motion);
}

// Lateness of every sample a controller received from `streamer`-like sources on `domain`.
std::vector<double> Collect(Client& controller, std::size_t samples) {
  TrajectoryCapture capture;
  const auto until =
      Clock::now() + milliseconds(static_cast<int>(1000 * samples / kStreamRateHz)) + kSafety;
  while (capture.finished() < 1 && Clock::now() < until) {
    if (auto r = controller.NextTrajectoryChunk(milliseconds(100))) capture.Add(*r);
  }
  if (capture.finished() < 1 || capture.trajectories()[0].samples.size() != samples) {
    throw std::runtime_error("the bench stream did not arrive whole");
  }
  return capture.trajectories()[0].lateness_s;
}

std::vector<double> StreamerJitter(double seconds) {
  Participant server(testing::kBenchStreamer, "bench streamer");
  const ServiceConfig config;
  TrajectoryStreamer streamer(server, config);
  Client controller("", testing::kBenchStreamer);
  controller.SubscribeTrajectory();
  if (!streamer.WaitForSubscribers(1, kSafety) ||
      !controller.WaitForTrajectoryWriters(1, kSafety)) {
    throw std::runtime_error("the streamer and the controller did not match");
  }
  StreamRequest r = BenchStream(seconds);
  const std::size_t n = r.samples.size();
  streamer.Start(std::move(r));
  return Collect(controller, n);
}

// The same chunks from a plain writer loop: sleep_until each sample's time, write it.
std::vector<double> PlainStreamJitter(double seconds) {
  Participant server(testing::kBenchPlainStream, "bench plain stream");
  Topic<deformd::msg::TrajectoryChunkPubSubType> topic(server, kTrajectoryTopic);
  // deformd's lease: the controller (a Client) asks for it.
  EndpointQos qos = kTrajectoryQos;
  qos.liveliness_lease_s = ServiceConfig().liveliness_lease_s;
  Writer<deformd::msg::TrajectoryChunkPubSubType> writer(topic, qos);
  Client controller("", testing::kBenchPlainStream);
  controller.SubscribeTrajectory();
  if (!writer.WaitForReaders(1, kSafety) || !controller.WaitForTrajectoryWriters(1, kSafety)) {
    throw std::runtime_error("the plain writer and the controller did not match");
  }
  const StreamRequest r = BenchStream(seconds);
  const auto start = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                        r.start - std::chrono::system_clock::now());
  const auto prepared = PrepareStream(r, start);
  std::thread sender([&] {
    for (std::size_t k = 0; k < prepared->chunks.size(); ++k) {
      std::this_thread::sleep_until(start + prepared->send_offsets[k]);
      writer.Write(prepared->chunks[k]);
    }
  });
  auto lateness = Collect(controller, r.samples.size());
  sender.join();
  return lateness;
}

void Row(const std::string& what, const Stats& s) {
  std::cout << std::left << std::setw(64) << what << std::right << std::fixed
            << std::setprecision(3) << std::setw(9) << s.p50_ms << std::setw(9) << s.p99_ms
            << std::setw(9) << s.max_ms << std::setw(7) << s.n << "\n";
}

nlohmann::json Json(const Stats& s) {
  return {{"p50_ms", s.p50_ms}, {"p99_ms", s.p99_ms}, {"max_ms", s.max_ms}, {"n", s.n}};
}

}  // namespace
}  // namespace deformd::service

namespace deformd::service {
namespace {

// One figure, measured in this process; its JSON on stdout.
nlohmann::json RunPart(const std::string& part, int requests, double stream_seconds,
                       const std::string& keystore) {
  if (part == "reply") {
    return Json(Summarise(ReplyLatency(requests)));
  }
  if (part == "reply-secure") {
    if (keystore.empty()) throw std::runtime_error("--part reply-secure needs --keystore");
    return Json(Summarise(ReplyLatency(requests, keystore)));
  }
  if (part == "plan-ping-pong") {
    deformd::srv::Plan_Response response;
    response.status(deformd::srv::SOLVED);
    response.message("solved");
    PingPong<deformd::srv::Plan_RequestPubSubType, deformd::srv::Plan_ResponsePubSubType> pp(
        testing::kBenchPingPong, "plan");
    return Json(Summarise(pp.Run(BenchRequest(), response, requests)));
  }
  if (part == "chunk-ping-pong") {
    const auto prepared = PrepareStream(BenchStream(0.01), Clock::now());
    PingPong<deformd::msg::TrajectoryChunkPubSubType, deformd::msg::TrajectoryChunkPubSubType> pp(
        testing::kBenchPingPong, "chunk");
    return Json(Summarise(pp.Run(prepared->chunks[1], prepared->chunks[1], requests)));
  }
  if (part == "streamer") {
    return Json(Summarise(StreamerJitter(stream_seconds)));
  }
  if (part == "plain-stream") {
    return Json(Summarise(PlainStreamJitter(stream_seconds)));
  }
  throw std::runtime_error("unknown --part '" + part + "'");
}

Stats FromJson(const nlohmann::json& j) {
  Stats s;
  s.p50_ms = j.at("p50_ms");
  s.p99_ms = j.at("p99_ms");
  s.max_ms = j.at("max_ms");
  s.n = j.at("n");
  return s;
}

}  // namespace
}  // namespace deformd::service

int main(int argc, char** argv) {
  using namespace deformd::service;
  CLI::App app{
      "service_bench: deformd's reply latency and streaming jitter over DDS, each beside "
      "a plain Fast DDS ping-pong of the same message in the same run"};
  std::string profile;
  int requests = 300;
  double stream_seconds = 2.0;
  bool json = false;
  std::string part;
  std::string keystore;
  app.add_option("--profile", profile,
                 "Fast DDS profile (deploy/fastdds/udp_loopback.xml or shm.xml); default "
                 "$FASTRTPS_DEFAULT_PROFILES_FILE");
  app.add_option("--requests", requests, "Plan requests and ping-pongs to time (default 300)")
      ->check(CLI::Range(10, 100000));
  app.add_option("--stream-seconds", stream_seconds, "Length of each 500 Hz stream, s (default 2)")
      ->check(CLI::Range(0.1, 60.0));
  app.add_flag("--json", json, "Print the figures as JSON");
  app.add_option("--part", part,
                 "Measure one figure in this process and print its JSON (reply, reply-secure, "
                 "plan-ping-pong, chunk-ping-pong, streamer, plain-stream); without it every part "
                 "runs in a process of its own, one after the other");
  app.add_option("--keystore", keystore,
                 "With --part reply-secure: a keystore with enclaves /deformd and /client "
                 "(without --part, one is made by deploy/keystore.sh in /tmp)");
  CLI11_PARSE(app, argc, argv);
  try {
    if (!part.empty()) {
      SetUpLog(LogLevel::kWarning);  // Stdout carries the part's JSON only.
      LoadProfiles(profile);
      std::cout << RunPart(part, requests, stream_seconds, keystore).dump() << "\n";
      return 0;
    }
    // A fresh process per figure: each starts with no participants, so discovery over the
    // loopback profile's initial peers (the first participant ids of a domain) always finds them.
    nlohmann::json figures;
    const std::string scratch = "/tmp/service_bench_" + std::to_string(::getpid());
    keystore = scratch + "_keystore";
    for (const std::vector<std::string>& args :
         {std::vector<std::string>{"create", keystore},
          std::vector<std::string>{"enclave", keystore, "/deformd", "deformd"},
          std::vector<std::string>{"enclave", keystore, "/client", "client"}}) {
      std::vector<std::string> argv = {"/bin/bash", DEFORMD_SOURCE_DIR "/deploy/keystore.sh"};
      argv.insert(argv.end(), args.begin(), args.end());
      deformd::testing::ChildProcess make(argv, scratch + ".out", scratch + ".err");
      if (make.Wait(std::chrono::seconds(60)) != 0) {
        throw std::runtime_error("deploy/keystore.sh failed: " +
                                 deformd::testing::ReadFile(scratch + ".err"));
      }
    }
    for (const char* p : {"reply", "reply-secure", "plan-ping-pong", "chunk-ping-pong", "streamer",
                          "plain-stream"}) {
      std::vector<std::string> args = {"/proc/self/exe",
                                       "--part",
                                       p,
                                       "--requests",
                                       std::to_string(requests),
                                       "--stream-seconds",
                                       std::to_string(stream_seconds)};
      if (!profile.empty()) {
        args.push_back("--profile");
        args.push_back(profile);
      }
      if (std::string(p) == "reply-secure") {
        args.push_back("--keystore");
        args.push_back(keystore);
      }
      args[0] = std::filesystem::read_symlink("/proc/self/exe").string();
      deformd::testing::ChildProcess child(args, scratch + ".out", scratch + ".err");
      const auto rc = child.Wait(std::chrono::seconds(120));
      if (rc != 0) {
        throw std::runtime_error(std::string("part ") + p +
                                 " failed: " + deformd::testing::ReadFile(scratch + ".err"));
      }
      figures[p] = nlohmann::json::parse(deformd::testing::ReadFile(scratch + ".out"));
    }
    std::remove((scratch + ".out").c_str());
    std::remove((scratch + ".err").c_str());
    std::filesystem::remove_all(keystore);
    const auto request = BenchRequest();
    deformd::srv::Plan_Response response;
    response.status(deformd::srv::SOLVED);
    response.message("solved");
    const auto prepared = PrepareStream(BenchStream(0.01), std::chrono::steady_clock::now());
    const std::size_t request_bytes = deformd::srv::Plan_Request::getCdrSerializedSize(request);
    const std::size_t response_bytes = deformd::srv::Plan_Response::getCdrSerializedSize(response);
    const std::size_t chunk_bytes =
        deformd::msg::TrajectoryChunk::getCdrSerializedSize(prepared->chunks[1]);
    if (json) {
      figures["request_bytes"] = request_bytes;
      figures["response_bytes"] = response_bytes;
      figures["chunk_bytes"] = chunk_bytes;
      std::cout << figures.dump(2) << "\n";
      return 0;
    }
    std::cout << std::left << std::setw(64) << "figure (ms)" << std::right << std::setw(9) << "p50"
              << std::setw(9) << "p99" << std::setw(9) << "max" << std::setw(7) << "n"
              << "\n";
    Row("reply round trip, planner returns at once (" + std::to_string(request_bytes) + " B / " +
            std::to_string(response_bytes) + " B)",
        FromJson(figures["reply"]));
    Row("  the same with DDS Security on (PKI-DH, permissions, AES-GCM)",
        FromJson(figures["reply-secure"]));
    Row("  plain Fast DDS ping-pong, same request/reply types",
        FromJson(figures["plan-ping-pong"]));
    Row("stream at 500 Hz: arrival after schedule, TrajectoryStreamer",
        FromJson(figures["streamer"]));
    Row("  plain writer, sleep_until + write, same chunks", FromJson(figures["plain-stream"]));
    Row("  plain Fast DDS ping-pong of one chunk (" + std::to_string(chunk_bytes) +
            " B), round trip",
        FromJson(figures["chunk-ping-pong"]));
  } catch (const std::exception& e) {
    std::cerr << "service_bench: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
