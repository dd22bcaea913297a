// deformctl publish-map FILE | --scenario FILE: publish an OctoMap on rt/octomap_binary as
// octomap_server does (octomap_msgs/Octomap, RELIABLE, TRANSIENT_LOCAL), from a .bt or .ot file or
// from a scenario's obstacles rasterised as `deformctl plan-offline` rasterises them, and wait
// until deformd (or every reader asked for) acknowledged it.
#include <octomap/OcTree.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "deformd/perception/octomap_decoder.h"
#include "deformd/perception/scene.h"
#include "deformd/service/cli.h"
#include "deformd/service/client.h"
#include "deformd/service/dds_options.h"
#include "deformd/service/scenario_file.h"
#include "deformd/service/scenario_run.h"
#include "deformd/service/topics.h"

namespace deformd::service {
namespace {

struct PublishMapOptions {
  DdsOptions dds;
  std::string file;
  std::string scenario;
  std::string frame_id = "map";
  int readers = 1;
  double timeout_s = 10.0;
  bool json = false;
};

bool EndsWith(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

void SetData(octomap_msgs::msg::Octomap* message, const std::string& bytes) {
  std::vector<std::int8_t> data(bytes.size());
  for (std::size_t i = 0; i < bytes.size(); ++i) data[i] = static_cast<std::int8_t>(bytes[i]);
  message->data(std::move(data));
}

// A .bt file travels as octomap_msgs binary data (writeBinaryData), a .ot file as full data
// (writeData), as octomap_msgs::binaryMapToMsg and fullMapToMsg make them.
octomap_msgs::msg::Octomap MessageFromFile(const std::string& path) {
  const bool full = EndsWith(path, ".ot");
  if (!full && !EndsWith(path, ".bt")) {
    throw std::runtime_error(path + ": not an OctoMap file name (expected .bt or .ot)");
  }
  const perception::DecodeResult decoded = perception::ReadOctomapFile(path);
  if (!decoded.ok()) throw std::runtime_error(decoded.error);
  octomap_msgs::msg::Octomap m;
  m.resolution(decoded.map->resolution());
  m.binary(!full);
  m.id("OcTree");
  if (full) {
    std::ostringstream out;
    decoded.map->octree().writeData(out);
    SetData(&m, out.str());
  } else {
    SetData(&m, perception::EncodeOctomapBinary(*decoded.map));
  }
  return m;
}

octomap_msgs::msg::Octomap MessageFromScenario(const std::string& path) {
  const Scenario scenario = LoadScenario(path);
  const perception::OccupancyMap map = ScenarioMap(scenario);
  octomap_msgs::msg::Octomap m;
  m.resolution(map.resolution());
  m.binary(true);
  m.id("OcTree");
  SetData(&m, perception::EncodeOctomapBinary(map));
  return m;
}

void RunPublishMap(const PublishMapOptions& o, int& exit_code) {
  if (o.file.empty() == o.scenario.empty()) {
    throw std::runtime_error("give either an OctoMap FILE (.bt or .ot) or --scenario FILE");
  }
  if (!std::isfinite(o.timeout_s) || o.timeout_s <= 0.0 || o.timeout_s > 3600.0) {
    throw std::runtime_error("--timeout must be between 0 and 3600 seconds");
  }
  if (o.readers < 1 || o.readers > 1000) {
    throw std::runtime_error("--readers must be between 1 and 1000");
  }
  octomap_msgs::msg::Octomap map =
      o.scenario.empty() ? MessageFromFile(o.file) : MessageFromScenario(o.scenario);
  map.header().frame_id(o.frame_id);
  const auto now = std::chrono::system_clock::now().time_since_epoch();
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(now).count();
  map.header().stamp().sec(static_cast<std::int32_t>(ns / 1000000000));
  map.header().stamp().nanosec(static_cast<std::uint32_t>(ns % 1000000000));

  Client client(o.dds.profile, o.dds.domain_id,
                ClientQos{o.dds.exclusive_ownership, o.dds.liveliness_lease_s}, o.dds.security);
  const auto t0 = std::chrono::steady_clock::now();
  const auto timeout = std::chrono::milliseconds(static_cast<long long>(o.timeout_s * 1000.0));
  if (!client.PublishMap(map, o.readers, timeout)) {
    std::ostringstream what;
    what << "the map was not acknowledged by " << o.readers << " reader(s) of " << kOctomapTopic
         << " on DDS domain " << o.dds.domain_id << " within " << o.timeout_s
         << " s: is deformd serving there with --config?";
    throw std::runtime_error(what.str());
  }
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const std::string source = o.scenario.empty() ? o.file : o.scenario;
  if (o.json) {
    const nlohmann::json j = {
        {"source", source},     {"topic", kOctomapTopic},         {"binary", map.binary()},
        {"id", map.id()},       {"resolution", map.resolution()}, {"bytes", map.data().size()},
        {"acknowledged_ms", ms}};
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << "published " << source << " on " << kOctomapTopic << " ("
              << (map.binary() ? "binary" : "full") << " " << map.id() << ", " << map.resolution()
              << " m, " << map.data().size() << " bytes); acknowledged in " << ms << " ms\n";
  }
  exit_code = 0;
}

}  // namespace

void AddPublishMapCommand(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<PublishMapOptions>();
  CLI::App* cmd = app.add_subcommand(
      "publish-map",
      "Publish an OctoMap on rt/octomap_binary (as octomap_server does) from a .bt/.ot file or a "
      "scenario's obstacles, and wait until deformd acknowledged it");
  AddDdsOptions(*cmd, o->dds);
  AddClientQosOptions(*cmd, o->dds);
  cmd->add_option("FILE", o->file, "OctoMap file: .bt is sent as binary data, .ot as full data");
  cmd->add_option("--scenario", o->scenario,
                  "Scenario file (deploy/scenarios/*.yaml): its obstacles rasterised at its "
                  "resolution, as plan-offline rasterises them, sent as binary data");
  cmd->add_option("--frame-id", o->frame_id, "header.frame_id of the message (default map)");
  cmd->add_option("--readers", o->readers,
                  "Wait until this many readers of rt/octomap_binary acknowledged it (default 1)");
  cmd->add_option("--timeout", o->timeout_s,
                  "Seconds to wait for the readers and their acknowledgement (default 10)");
  cmd->add_flag("--json", o->json, "Print what was published as JSON");
  cmd->callback([o, &exit_code] { RunPublishMap(*o, exit_code); });
}

}  // namespace deformd::service
