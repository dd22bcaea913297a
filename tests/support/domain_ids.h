// The one place DDS domain ids of tests, benchmarks and the demo are handed out, so that tests
// running side by side (ctest -j) never see each other's participants. Ranges:
//   10-29  foundation: profiles, sockets, round trips, serve/status, the demo
//   30-69  the service (plan requests, maps, streams, many clients, security, standby)
//   70-89  benchmarks
//   90-99  ROS 2 cells: peers of another vendor (Cyclone DDS), ROS graph, QoS
// deploy/demo.sh uses kDemo (20); keep the number there in step with this file.
// Every id but kDemo is shifted by the CMake cache variable DEFORMD_TEST_DOMAIN_OFFSET (0 unless
// set, e.g. `DEFORMD_TEST_DOMAIN_OFFSET=100 bash deploy/test.sh`), so that two checkouts can run
// their tests on one machine at once.
#pragma once

#include <cstdint>

#ifndef DEFORMD_TEST_DOMAIN_OFFSET
#error "DEFORMD_TEST_DOMAIN_OFFSET is set by deformd_add_test (cmake/DeformdTargets.cmake)"
#endif

namespace deformd::testing {

inline constexpr std::uint32_t kDomainOffset = DEFORMD_TEST_DOMAIN_OFFSET;

inline constexpr std::uint32_t kLoopbackSocketsUdp = kDomainOffset + 10;
inline constexpr std::uint32_t kLoopbackSocketsShm = kDomainOffset + 11;
inline constexpr std::uint32_t kOctomapRoundTripUdp = kDomainOffset + 12;
inline constexpr std::uint32_t kOctomapRoundTripShm = kDomainOffset + 13;
inline constexpr std::uint32_t kServeStatusUdp = kDomainOffset + 14;
inline constexpr std::uint32_t kServeStatusShm = kDomainOffset + 15;
inline constexpr std::uint32_t kDdsEntitiesUdp = kDomainOffset + 16;
inline constexpr std::uint32_t kDdsEntitiesShm = kDomainOffset + 17;
inline constexpr std::uint32_t kDdsProfiles = kDomainOffset + 18;
inline constexpr std::uint32_t kDemo = 20;
inline constexpr std::uint32_t kPlanServiceUdp = kDomainOffset + 21;
inline constexpr std::uint32_t kPlanServiceShm = kDomainOffset + 22;
inline constexpr std::uint32_t kDeformdPlanUdp = kDomainOffset + 23;
inline constexpr std::uint32_t kDeformdPlanShm = kDomainOffset + 24;
// 30-39: deformd serving plans over DDS, one domain per test.
inline constexpr std::uint32_t kServiceMatchesPlanOffline = kDomainOffset + 30;
inline constexpr std::uint32_t kServiceCorruptMap = kDomainOffset + 31;
inline constexpr std::uint32_t kServiceManyClients = kDomainOffset + 32;
inline constexpr std::uint32_t kServiceMapWhilePlanning = kDomainOffset + 33;
inline constexpr std::uint32_t kServiceMalformedUdp = kDomainOffset + 34;
inline constexpr std::uint32_t kServiceMalformedShm = kDomainOffset + 35;
inline constexpr std::uint32_t kServiceValidation = kDomainOffset + 36;
inline constexpr std::uint32_t kGeb079PlateUdp = kDomainOffset + 37;
inline constexpr std::uint32_t kGeb079PlateShm = kDomainOffset + 38;
inline constexpr std::uint32_t kServiceFirstPath = kDomainOffset + 39;
// 40-44: deformd under DDS Security.
inline constexpr std::uint32_t kSecurityAuthenticatedPlan = kDomainOffset + 40;
inline constexpr std::uint32_t kSecurityUnauthenticatedPeer = kDomainOffset + 41;
inline constexpr std::uint32_t kSecurityMapPermission = kDomainOffset + 42;
// 45-49: a second instance, a primary and its standby, liveliness, the stop.
inline constexpr std::uint32_t kSecondInstance = kDomainOffset + 45;
inline constexpr std::uint32_t kStandbyTakesOver = kDomainOffset + 46;
inline constexpr std::uint32_t kLivelinessLost = kDomainOffset + 47;
inline constexpr std::uint32_t kStopRefusesQueued = kDomainOffset + 48;
// 60-69: trajectory streaming (replacement, lateness, capture).
inline constexpr std::uint32_t kTrajectoryStreamerUdp = kDomainOffset + 60;
inline constexpr std::uint32_t kTrajectoryStreamerShm = kDomainOffset + 61;
inline constexpr std::uint32_t kStreamReplaceUdp = kDomainOffset + 62;
inline constexpr std::uint32_t kStreamReplaceShm = kDomainOffset + 63;
inline constexpr std::uint32_t kWatchUdp = kDomainOffset + 64;
inline constexpr std::uint32_t kWatchShm = kDomainOffset + 65;
inline constexpr std::uint32_t kStalledControllerUdp = kDomainOffset + 66;
inline constexpr std::uint32_t kStalledControllerShm = kDomainOffset + 67;
inline constexpr std::uint32_t kStreamCap = kDomainOffset + 68;
// 70-73: deformd serve with a workspace roadmap (loaded, refused).
inline constexpr std::uint32_t kWorkspaceRoadmapUdp = kDomainOffset + 70;
inline constexpr std::uint32_t kWorkspaceRoadmapShm = kDomainOffset + 71;
inline constexpr std::uint32_t kWorkspaceRoadmapRefusedUdp = kDomainOffset + 72;
inline constexpr std::uint32_t kWorkspaceRoadmapRefusedShm = kDomainOffset + 73;
// 80-84: bench/service_bench (reply latency, ping-pongs, the two 500 Hz streams, reply latency
// under DDS Security).
inline constexpr std::uint32_t kBenchReplyLatency = kDomainOffset + 80;
inline constexpr std::uint32_t kBenchPingPong = kDomainOffset + 81;
inline constexpr std::uint32_t kBenchStreamer = kDomainOffset + 82;
inline constexpr std::uint32_t kBenchPlainStream = kDomainOffset + 83;
inline constexpr std::uint32_t kBenchReplyLatencySecure = kDomainOffset + 84;
// 85: bench/soak_bench (deformd under clients and maps for a bounded time), its smoke test.
inline constexpr std::uint32_t kSoakBench = kDomainOffset + 85;
// 90-99: a ROS 2 cell, and peers of another vendor (Cyclone DDS).
inline constexpr std::uint32_t kCycloneFirstTrajectoryUdp = kDomainOffset + 90;
inline constexpr std::uint32_t kCycloneFirstTrajectoryShm = kDomainOffset + 91;
inline constexpr std::uint32_t kCycloneRequestLayoutUdp = kDomainOffset + 92;
inline constexpr std::uint32_t kCycloneRequestLayoutShm = kDomainOffset + 93;
inline constexpr std::uint32_t kUnlatchedMapUdp = kDomainOffset + 94;
inline constexpr std::uint32_t kUnlatchedMapShm = kDomainOffset + 95;
inline constexpr std::uint32_t kActuatorTrajectoryUdp = kDomainOffset + 96;
inline constexpr std::uint32_t kActuatorTrajectoryShm = kDomainOffset + 97;
inline constexpr std::uint32_t kRosGraphUdp = kDomainOffset + 98;
inline constexpr std::uint32_t kRosGraphShm = kDomainOffset + 99;
/// Nothing ever serves here: for tests of what clients say when no deformd answers.
inline constexpr std::uint32_t kNobodyServes = kDomainOffset + 29;

}  // namespace deformd::testing
