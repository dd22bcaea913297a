#include "deformd/service/trajectory_capture.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

namespace deformd::service {
namespace {

using nlohmann::json;

constexpr const char* kCaptureFormat = "deformd-trajectory-capture";

std::chrono::system_clock::time_point FromStamp(const builtin_interfaces::msg::Time& t) {
  return std::chrono::system_clock::time_point(
      std::chrono::duration_cast<std::chrono::system_clock::duration>(
          std::chrono::seconds(t.sec()) + std::chrono::nanoseconds(t.nanosec())));
}

planner::Pose FromWire(const geometry_msgs::msg::Pose& p) {
  planner::Pose X = planner::Pose::Identity();
  Eigen::Quaterniond q(p.orientation().w(), p.orientation().x(), p.orientation().y(),
                       p.orientation().z());
  if (q.norm() > 0.0) {
    X.linear() = q.normalized().toRotationMatrix();
  }
  X.translation() = Eigen::Vector3d(p.position().x(), p.position().y(), p.position().z());
  return X;
}

planner::TrajectorySample FromWire(const deformd::msg::TrajectorySample& w) {
  planner::TrajectorySample s;
  s.t = w.time_from_start_s();
  s.m = Eigen::Map<const Eigen::VectorXd>(w.constraint().data(),
                                          static_cast<Eigen::Index>(w.constraint().size()));
  s.X_WO = FromWire(w.object_pose());
  s.X_WA1 = FromWire(w.grasp1_pose());
  s.X_WA2 = FromWire(w.grasp2_pose());
  s.branch = w.branch();
  s.p_WS.reserve(w.shape_points().size());
  for (const auto& p : w.shape_points()) {
    s.p_WS.emplace_back(p.x(), p.y(), p.z());
  }
  return s;
}

double Seconds(std::chrono::system_clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

json PoseJson(const planner::Pose& X) {
  const Eigen::Quaterniond q(X.rotation());
  return {{"xyz", {X.translation().x(), X.translation().y(), X.translation().z()}},
          {"quat_wxyz", {q.w(), q.x(), q.y(), q.z()}}};
}

json SampleJson(const planner::TrajectorySample& s) {
  json points = json::array();
  for (const Eigen::Vector3d& p : s.p_WS) {
    points.push_back({p.x(), p.y(), p.z()});
  }
  json j = {{"t", s.t},
            {"m", std::vector<double>(s.m.data(), s.m.data() + s.m.size())},
            {"X_WO", PoseJson(s.X_WO)},
            {"X_WA1", PoseJson(s.X_WA1)},
            {"X_WA2", PoseJson(s.X_WA2)},
            {"p_WS", points}};
  if (s.branch >= 0) j["branch"] = s.branch;
  return j;
}

// Reading: every failure names the file and the place in it.
class PathReader {
 public:
  explicit PathReader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void Fail(const std::string& what) const {
    throw std::runtime_error(file_ + ": " + what);
  }

  double Number(const json& j, const std::string& where) const {
    if (!j.is_number()) Fail(where + ": expected a number");
    const double v = j.get<double>();
    if (!std::isfinite(v)) Fail(where + ": expected a finite number");
    return v;
  }

  std::vector<double> Numbers(const json& j, const std::string& where, std::size_t size) const {
    if (!j.is_array()) Fail(where + ": expected an array of numbers");
    if (size != 0 && j.size() != size) {
      Fail(where + ": expected " + std::to_string(size) + " numbers, got " +
           std::to_string(j.size()));
    }
    std::vector<double> v;
    for (std::size_t i = 0; i < j.size(); ++i) {
      v.push_back(Number(j[i], where + "[" + std::to_string(i) + "]"));
    }
    return v;
  }

  const json& Field(const json& j, const char* name, const std::string& where) const {
    if (!j.is_object() || !j.contains(name)) Fail(where + ": no field '" + name + "'");
    return j.at(name);
  }

  planner::Pose Pose(const json& j, const std::string& where) const {
    const auto xyz = Numbers(Field(j, "xyz", where), where + ".xyz", 3);
    const auto q = Numbers(Field(j, "quat_wxyz", where), where + ".quat_wxyz", 4);
    Eigen::Quaterniond quat(q[0], q[1], q[2], q[3]);
    if (quat.norm() < 1e-9) Fail(where + ".quat_wxyz: the quaternion is zero");
    planner::Pose X = planner::Pose::Identity();
    X.linear() = quat.normalized().toRotationMatrix();
    X.translation() = Eigen::Vector3d(xyz[0], xyz[1], xyz[2]);
    return X;
  }

  planner::TrajectorySample Sample(const json& j, const std::string& where) const {
    planner::TrajectorySample s;
    s.t = Number(Field(j, "t", where), where + ".t");
    const auto m = Numbers(Field(j, "m", where), where + ".m", 0);
    s.m = Eigen::Map<const Eigen::VectorXd>(m.data(), static_cast<Eigen::Index>(m.size()));
    s.X_WO = Pose(Field(j, "X_WO", where), where + ".X_WO");
    s.X_WA1 = Pose(Field(j, "X_WA1", where), where + ".X_WA1");
    s.X_WA2 = Pose(Field(j, "X_WA2", where), where + ".X_WA2");
    if (j.contains("branch")) {
      const json& b = j.at("branch");
      if (!b.is_number_integer() || b.get<int>() < 0 || b.get<int>() > 255) {
        Fail(where + ".branch: expected a branch number from 0 to 255");
      }
      s.branch = b.get<int>();
    }
    if (j.contains("p_WS")) {
      const json& points = j.at("p_WS");
      if (!points.is_array()) Fail(where + ".p_WS: expected an array of [x, y, z]");
      for (std::size_t i = 0; i < points.size(); ++i) {
        const auto p = Numbers(points[i], where + ".p_WS[" + std::to_string(i) + "]", 3);
        s.p_WS.emplace_back(p[0], p[1], p[2]);
      }
    }
    return s;
  }

  std::vector<planner::TrajectorySample> Samples(const json& j, const std::string& where) const {
    if (!j.is_array()) Fail(where + ": expected an array of samples");
    std::vector<planner::TrajectorySample> samples;
    for (std::size_t i = 0; i < j.size(); ++i) {
      samples.push_back(Sample(j[i], where + "[" + std::to_string(i) + "]"));
    }
    return samples;
  }

  PathFile Csv(const std::string& text) const {
    std::istringstream in(text);
    std::string line;
    std::getline(in, line);
    std::vector<std::string> header = Split(line);
    if (header.empty() || header[0] != "t") Fail("a CSV path must start with a header 't,...'");
    // Columns: t, the parameters, then 7 per frame for O, A1, A2.
    if (header.size() < 1 + 21) Fail("the CSV header has too few columns for t, m and 3 poses");
    const std::size_t num_m = header.size() - 22;
    if (header[1 + num_m] != "O_x") Fail("the CSV header has no O_x column after the parameters");
    PathFile out;
    int row = 1;
    while (std::getline(in, line)) {
      ++row;
      if (line.empty()) continue;
      const std::vector<std::string> cells = Split(line);
      const std::string where = "row " + std::to_string(row);
      if (cells.size() != header.size()) {
        Fail(where + ": expected " + std::to_string(header.size()) + " values, got " +
             std::to_string(cells.size()));
      }
      std::vector<double> v;
      for (std::size_t c = 0; c < cells.size(); ++c) {
        char* end = nullptr;
        const double x = std::strtod(cells[c].c_str(), &end);
        if (end == cells[c].c_str() || *end != '\0' || !std::isfinite(x)) {
          Fail(where + ", column " + header[c] + ": '" + cells[c] + "' is not a number");
        }
        v.push_back(x);
      }
      planner::TrajectorySample s;
      s.t = v[0];
      s.m = Eigen::Map<const Eigen::VectorXd>(v.data() + 1, static_cast<Eigen::Index>(num_m));
      planner::Pose* frames[] = {&s.X_WO, &s.X_WA1, &s.X_WA2};
      for (int f = 0; f < 3; ++f) {
        const double* p = v.data() + 1 + num_m + 7 * f;
        Eigen::Quaterniond q(p[3], p[4], p[5], p[6]);
        if (q.norm() < 1e-9) Fail(where + ": a quaternion is zero");
        frames[f]->linear() = q.normalized().toRotationMatrix();
        frames[f]->translation() = Eigen::Vector3d(p[0], p[1], p[2]);
      }
      out.samples.push_back(std::move(s));
    }
    return out;
  }

 private:
  static std::vector<std::string> Split(const std::string& line) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) {
      if (!cell.empty() && cell.back() == '\r') cell.pop_back();
      cells.push_back(cell);
    }
    return cells;
  }

  std::string file_;
};

}  // namespace

double CapturedTrajectory::measured_rate_hz() const {
  const double span = Seconds(last_arrival - first_arrival);
  if (samples.size() < 2 || span <= 0.0) {
    return 0.0;
  }
  return static_cast<double>(samples.size() - 1) / span;
}

void TrajectoryCapture::Add(const ReceivedChunk& received) {
  const deformd::msg::TrajectoryChunk& c = received.chunk;
  auto [it, inserted] = index_.try_emplace(c.trajectory_id(), trajectories_.size());
  if (inserted) {
    CapturedTrajectory t;
    t.trajectory_id = c.trajectory_id();
    t.object_id = c.object_id();
    t.rate_hz = c.rate_hz();
    t.start = FromStamp(c.header().stamp());
    trajectories_.push_back(std::move(t));
    next_sequence_[c.trajectory_id()] = 0;
  }
  CapturedTrajectory& t = trajectories_[it->second];
  std::uint32_t& next = next_sequence_[c.trajectory_id()];
  ++t.chunks;
  if (t.final_received || c.sequence_number() < next) {
    ++t.out_of_order;
    return;
  }
  if (c.sequence_number() > next) {
    t.gaps.emplace_back(next, c.sequence_number() - 1);
  }
  next = c.sequence_number() + 1;
  if (!c.samples().empty()) {
    if (t.samples.empty()) {
      t.first_arrival = received.received;
    }
    t.last_arrival = received.received;
  }
  for (const auto& w : c.samples()) {
    t.samples.push_back(FromWire(w));
    const auto due = t.start + std::chrono::duration_cast<std::chrono::system_clock::duration>(
                                   std::chrono::duration<double>(w.time_from_start_s()));
    t.lateness_s.push_back(Seconds(received.received - due));
  }
  t.final_received = c.is_final();
}

int TrajectoryCapture::finished() const {
  return static_cast<int>(
      std::count_if(trajectories_.begin(), trajectories_.end(),
                    [](const CapturedTrajectory& t) { return t.final_received; }));
}

double Percentile(std::vector<double> values, double q) {
  if (values.empty()) {
    return 0.0;
  }
  const double rank = std::ceil(q * static_cast<double>(values.size()));
  const std::size_t i =
      std::min(values.size() - 1, static_cast<std::size_t>(std::max(1.0, rank)) - 1);
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(i), values.end());
  return values[i];
}

void WriteCapture(const std::string& path, const std::vector<CapturedTrajectory>& trajectories) {
  json list = json::array();
  for (const CapturedTrajectory& t : trajectories) {
    json samples = json::array();
    for (const auto& s : t.samples) {
      samples.push_back(SampleJson(s));
    }
    json gaps = json::array();
    for (const auto& [first, last] : t.gaps) {
      gaps.push_back({first, last});
    }
    list.push_back({{"trajectory_id", t.trajectory_id},
                    {"object_id", t.object_id},
                    {"rate_hz", t.rate_hz},
                    {"start_unix_s", Seconds(t.start.time_since_epoch())},
                    {"chunks", t.chunks},
                    {"gaps", gaps},
                    {"out_of_order", t.out_of_order},
                    {"final_received", t.final_received},
                    {"measured_rate_hz", t.measured_rate_hz()},
                    {"samples", samples}});
  }
  const json doc = {{"format", kCaptureFormat}, {"version", 1}, {"trajectories", list}};
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  if (!file) throw std::runtime_error("cannot write the capture to " + path);
  file << doc.dump(1) << "\n";
  if (!file.flush()) throw std::runtime_error("cannot write the capture to " + path);
}

PathFile ReadPathFile(const std::string& path, std::uint64_t trajectory_id) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw std::runtime_error(path + ": cannot be read (no such file, or no permission)");
  }
  std::ostringstream text;
  text << in.rdbuf();
  const std::string body = text.str();
  PathReader reader(path);
  const auto first = body.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) reader.Fail("the file is empty");
  PathFile out;
  if (body[first] == 't') {
    out = reader.Csv(body);
  } else {
    json doc;
    try {
      doc = json::parse(body);
    } catch (const json::parse_error& e) {
      reader.Fail(std::string("not JSON and not a CSV path: ") + e.what());
    }
    if (doc.is_array()) {
      out.samples = reader.Samples(doc, "samples");
    } else if (doc.is_object() && doc.value("format", "") == kCaptureFormat) {
      const json& list = reader.Field(doc, "trajectories", "capture");
      if (!list.is_array()) reader.Fail("trajectories: expected an array");
      const json* chosen = nullptr;
      for (const json& t : list) {
        const bool has_samples =
            t.contains("samples") && t.at("samples").is_array() && !t.at("samples").empty();
        if (trajectory_id != 0 ? t.value("trajectory_id", std::uint64_t{0}) == trajectory_id
                               : has_samples) {
          chosen = &t;
        }
      }
      if (chosen == nullptr) {
        reader.Fail(trajectory_id != 0
                        ? "the capture holds no trajectory " + std::to_string(trajectory_id)
                        : "the capture holds no trajectory with samples");
      }
      out.object_id = chosen->value("object_id", "");
      out.samples = reader.Samples(reader.Field(*chosen, "samples", "trajectory"), "samples");
    } else {
      reader.Fail(
          "not a path file: expected a deformctl watch capture or a plan-offline --out file");
    }
  }
  if (out.samples.empty()) reader.Fail("the path has no samples");
  const Eigen::Index m = out.samples.front().m.size();
  for (std::size_t i = 0; i < out.samples.size(); ++i) {
    if (out.samples[i].m.size() != m) {
      reader.Fail("sample " + std::to_string(i) + " has " +
                  std::to_string(out.samples[i].m.size()) + " constraint values, sample 0 has " +
                  std::to_string(m));
    }
  }
  return out;
}

}  // namespace deformd::service
