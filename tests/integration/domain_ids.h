// The one place DDS domain ids of tests, benchmarks and the demo are handed out, so that tests
// running side by side (ctest -j) never see each other's participants. Ranges per issue:
//   10-29  foundation (this issue): profiles, sockets, round trips, serve/status, the demo
//   30-69  the service issue (plan requests, maps, streams, many clients)
//   70-89  benchmarks
// deploy/demo.sh uses kDemo (20); keep the number there in step with this file.
#pragma once

#include <cstdint>

namespace deformd::testing {

inline constexpr std::uint32_t kLoopbackSocketsUdp = 10;
inline constexpr std::uint32_t kLoopbackSocketsShm = 11;
inline constexpr std::uint32_t kOctomapRoundTripUdp = 12;
inline constexpr std::uint32_t kOctomapRoundTripShm = 13;
inline constexpr std::uint32_t kServeStatusUdp = 14;
inline constexpr std::uint32_t kServeStatusShm = 15;
inline constexpr std::uint32_t kDdsEntitiesUdp = 16;
inline constexpr std::uint32_t kDdsEntitiesShm = 17;
inline constexpr std::uint32_t kDdsProfiles = 18;
inline constexpr std::uint32_t kDemo = 20;
inline constexpr std::uint32_t kPlanServiceUdp = 21;
inline constexpr std::uint32_t kPlanServiceShm = 22;
inline constexpr std::uint32_t kDeformdPlanUdp = 23;
inline constexpr std::uint32_t kDeformdPlanShm = 24;
// The service issue (30-69): deformd serving plans over DDS, one domain per test.
inline constexpr std::uint32_t kServiceMatchesPlanOffline = 30;
inline constexpr std::uint32_t kServiceCorruptMap = 31;
inline constexpr std::uint32_t kServiceManyClients = 32;
inline constexpr std::uint32_t kServiceMapWhilePlanning = 33;
inline constexpr std::uint32_t kServiceMalformedUdp = 34;
inline constexpr std::uint32_t kServiceMalformedShm = 35;
// 60-69: trajectory streaming (the stream part of the service issue).
inline constexpr std::uint32_t kTrajectoryStreamerUdp = 60;
inline constexpr std::uint32_t kTrajectoryStreamerShm = 61;
inline constexpr std::uint32_t kStreamReplaceUdp = 62;
inline constexpr std::uint32_t kStreamReplaceShm = 63;
inline constexpr std::uint32_t kWatchUdp = 64;
inline constexpr std::uint32_t kWatchShm = 65;
inline constexpr std::uint32_t kStalledControllerUdp = 66;
inline constexpr std::uint32_t kStalledControllerShm = 67;
// 80-83: bench/service_bench (reply latency, ping-pongs, the two 500 Hz streams).
inline constexpr std::uint32_t kBenchReplyLatency = 80;
inline constexpr std::uint32_t kBenchPingPong = 81;
inline constexpr std::uint32_t kBenchStreamer = 82;
inline constexpr std::uint32_t kBenchPlainStream = 83;
/// Nothing ever serves here: for tests of what clients say when no deformd answers.
inline constexpr std::uint32_t kNobodyServes = 29;

}  // namespace deformd::testing
