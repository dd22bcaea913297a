// deformctl map-info FILE [--json]: decodes an OctoMap file the way deformd does and prints what
// it holds, so a user can check a map before the service sees it.
#include <CLI/CLI.hpp>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "deformd/perception/octomap_decoder.h"
#include "deformd/service/cli.h"

namespace deformd::service {

void AddMapInfoCommand(CLI::App& app, int& exit_code) {
  struct Options {
    std::string file;
    bool json = false;
    double occupancy_threshold = 0.5;
    std::size_t max_bytes = perception::DecodeLimits{}.max_bytes;
  };
  auto options = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "map-info", "Decode an OctoMap file (.bt binary or .ot full) and print its figures");
  cmd->add_option("FILE", options->file, "OctoMap file to decode (.bt or .ot)")->required();
  cmd->add_flag("--json", options->json, "Print the figures as one JSON object");
  cmd->add_option("--occupancy-threshold", options->occupancy_threshold,
                  "Probability at or above which a leaf counts as occupied, in (0, 1)")
      ->capture_default_str();
  cmd->add_option("--max-bytes", options->max_bytes, "Refuse files larger than this many bytes")
      ->capture_default_str();
  cmd->callback([options, &exit_code] {
    if (!(options->occupancy_threshold > 0.0 && options->occupancy_threshold < 1.0)) {
      throw std::runtime_error("--occupancy-threshold " +
                               std::to_string(options->occupancy_threshold) +
                               " out of range (0, 1)");
    }
    perception::DecodeLimits limits;
    limits.max_bytes = options->max_bytes;
    const perception::DecodeResult decoded = perception::ReadOctomapFile(options->file, limits);
    if (!decoded.ok()) throw std::runtime_error(decoded.error);
    const perception::OccupancyMap& map = *decoded.map;
    const perception::MapStats stats =
        perception::ComputeMapStats(map, options->occupancy_threshold);
    const bool any = !stats.occupied_bounds.isEmpty();
    if (options->json) {
      nlohmann::json out;
      out["file"] = options->file;
      out["id"] = map.id();
      out["resolution"] = map.resolution();
      out["num_nodes"] = map.num_nodes();
      out["occupancy_threshold"] = options->occupancy_threshold;
      out["num_occupied_leaves"] = stats.num_occupied_leaves;
      out["num_free_leaves"] = stats.num_free_leaves;
      out["occupied_volume"] = stats.occupied_volume;
      if (any) {
        const Eigen::Vector3d& lo = stats.occupied_bounds.min();
        const Eigen::Vector3d& hi = stats.occupied_bounds.max();
        out["bounds"] = {{"min", {lo.x(), lo.y(), lo.z()}}, {"max", {hi.x(), hi.y(), hi.z()}}};
      } else {
        out["bounds"] = nullptr;
      }
      out["decode_ms"] = decoded.decode_seconds * 1e3;
      std::cout << out.dump(2) << "\n";
    } else {
      std::cout << "file            " << options->file << "\n"
                << "id              " << map.id() << "\n"
                << "resolution      " << map.resolution() << " m\n"
                << "nodes           " << map.num_nodes() << "\n"
                << "occupied leaves " << stats.num_occupied_leaves
                << " (p >= " << options->occupancy_threshold << ")\n"
                << "free leaves     " << stats.num_free_leaves << "\n"
                << "occupied volume " << stats.occupied_volume << " m^3\n";
      if (any) {
        const Eigen::IOFormat f(Eigen::StreamPrecision, Eigen::DontAlignCols, ", ", ", ", "", "",
                                "[", "]");
        std::cout << "bounds          " << stats.occupied_bounds.min().transpose().format(f)
                  << " .. " << stats.occupied_bounds.max().transpose().format(f) << " m\n";
      } else {
        std::cout << "bounds          none (nothing occupied)\n";
      }
      std::cout << "decode time     " << std::fixed << std::setprecision(2)
                << decoded.decode_seconds * 1e3 << " ms\n";
    }
    exit_code = 0;
  });
}

}  // namespace deformd::service
