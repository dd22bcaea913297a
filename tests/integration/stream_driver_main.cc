// A trajectory streamer without the planner, for the streaming integration tests: on the DDS
// domain given, it waits for one controller, streams "cell-1" a long trajectory (id 1), replaces
// it after --replace-after-ms with a short one (id 2), streams "cell-2" a trajectory of its own
// (id 3), and exits 0 once every stream ended and was acknowledged. With --samples N, it waits for
// --controllers controllers (default 1) and streams "cell-1" one trajectory of N samples (id 1)
// instead. With --linger-ms MS it then keeps the streamer (and so the writer's history) until
// SIGUSR1 or MS pass, so that a stopped controller, resumed, can catch up. It prints the samples
// sent and the writes Fast DDS refused.
//   stream_driver DOMAIN [--rate HZ] [--replace-after-ms MS] [--samples N] [--controllers K]
//                 [--linger-ms MS]
#include <signal.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <iostream>
#include <string>
#include <thread>

#include "deformd/service/dds_profiles.h"
#include "deformd/service/trajectory_streamer.h"
#include "stream_requests.h"

namespace {

using deformd::service::StreamRequest;

volatile std::sig_atomic_t linger_ended = 0;
extern "C" void EndLinger(int /*signal*/) { linger_ended = 1; }

StreamRequest Stream(const std::string& client, std::uint64_t id, int n, double rate_hz,
                     double x0) {
  deformd::testing::LinearMotion motion;
  motion.dm = -0.0001;
  motion.p0 = Eigen::Vector3d(x0, 0.0, 0.1);
  motion.shape_points = true;
  return deformd::testing::LinearStream(
      client, id, n, rate_hz, std::chrono::system_clock::now() + std::chrono::milliseconds(20),
      motion);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: stream_driver DOMAIN [--rate HZ] [--replace-after-ms MS] [--samples N] "
                 "[--controllers K] [--linger-ms MS]\n";
    return 2;
  }
  const auto domain = static_cast<std::uint32_t>(std::stoul(argv[1]));
  double rate = 200.0;
  int replace_after_ms = 300;
  int samples = 0;  // 0: the replace scenario.
  int controllers = 1;
  int linger_ms = 0;
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--rate") rate = std::stod(argv[i + 1]);
    if (flag == "--replace-after-ms") replace_after_ms = std::stoi(argv[i + 1]);
    if (flag == "--samples") samples = std::stoi(argv[i + 1]);
    if (flag == "--controllers") controllers = std::stoi(argv[i + 1]);
    if (flag == "--linger-ms") linger_ms = std::stoi(argv[i + 1]);
  }
  std::signal(SIGUSR1, EndLinger);  // Before any controller can see us: the test may send it early.
  try {
    deformd::service::LoadProfiles("");
    deformd::service::Participant participant(domain, "stream driver");
    const deformd::service::ServiceConfig config;
    deformd::service::TrajectoryStreamer streamer(participant, config);
    if (!streamer.WaitForSubscribers(controllers, std::chrono::seconds(20))) {
      std::cerr << "stream_driver: fewer than " << controllers
                << " controllers subscribed within 20 s\n";
      return 3;
    }
    std::uint64_t streams = 1;
    if (samples > 0) {
      streamer.Start(Stream("cell-1", 1, samples, rate, -0.3));
    } else {
      streamer.Start(Stream("cell-1", 1, static_cast<int>(4 * rate), rate, -0.3));  // 4 s.
      streamer.Start(Stream("cell-2", 3, static_cast<int>(0.5 * rate), rate, 0.0));
      std::this_thread::sleep_for(std::chrono::milliseconds(replace_after_ms));
      streamer.Start(Stream("cell-1", 2, static_cast<int>(0.3 * rate), rate, -0.1));
      streams = 3;
    }
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    // Until every stream ended; a single stream also until its last sample went out (the thread
    // adopts it after Start returns, so in_flight is 0 for a moment).
    auto running = [&] {
      const deformd::service::StreamerFigures f = streamer.figures();
      return f.streams_in_flight > 0 || f.streams_started < streams ||
             f.samples_sent < static_cast<std::uint64_t>(samples);
    };
    while (running()) {
      if (std::chrono::steady_clock::now() > until) {
        std::cerr << "stream_driver: streams did not end within 20 s\n";
        return 4;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    const deformd::service::StreamerFigures figures = streamer.figures();
    std::cout << "replaced " << figures.streams_replaced << "\nsamples sent "
              << figures.samples_sent << "\nwrite failures " << figures.write_failures << "\n"
              << std::flush;
    const auto linger_until =
        std::chrono::steady_clock::now() + std::chrono::milliseconds(linger_ms);
    while (!linger_ended && std::chrono::steady_clock::now() < linger_until) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  } catch (const std::exception& e) {  // The streamer's destructor waited for acknowledgments.
    std::cerr << "stream_driver: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
