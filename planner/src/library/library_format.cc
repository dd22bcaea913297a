// The deformation library's file: what Serialize writes and Parse reads, in the checksummed
// framing that the roadmap file shares (DESIGN.md §4). The build is in deformation_library.cc.
#include <algorithm>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <utility>

#include "../byte_codec.h"
#include "../file_framing.h"
#include "deformd/planner/check.h"
#include "deformd/planner/library/checksum.h"
#include "deformd/planner/library/deformation_library.h"
#include "deformd/planner/library/library_file.h"
#include "summary_counts.h"

namespace deformd::planner {
namespace {

using library_detail::ByteReader;
using library_detail::ByteWriter;
using library_detail::CountRefusal;
using library_detail::OutOfBytes;

// File format, version 2, every number little-endian, doubles as their IEEE 754 bits:
//   "DEFORMDL" | u32 version | text model type | text ParameterText() | u64 FNV-1a of that text |
//   u32 constraints | u32 coordinates | u64 body length | u64 body FNV-1a | u64 header FNV-1a
//   (over every byte before it) | body.
// Body: build options (seed, samples drawn, K, max step, solver and continuation settings),
// rejection counts, deformations (sample, branch, m, x, energy, strains, grasp frames, surface
// samples, vertices unless they are the samples, triangles unless the previous deformation's,
// bounds), edges (a, b, steps, largest step move, d_d, then u8 1 and the steps - 1 intermediate
// states of its walk as `coordinates` doubles each, or u8 0) and refused pairs (a, b, reason).
// Version 1 is the same without the edges' states (neither the flag nor the states).
// A text is a u64 length and its bytes; a vector a u64 count and its items.
constexpr char kMagic[8] = {'D', 'E', 'F', 'O', 'R', 'M', 'D', 'L'};

std::string Hex(std::uint64_t v) {
  char text[19];
  std::snprintf(text, sizeof text, "0x%016llx", static_cast<unsigned long long>(v));
  return text;
}

// The first line where two parameter texts differ, for a message a user can act on.
std::string FirstDifference(const std::string& ours, const std::string& theirs) {
  std::size_t a = 0, b = 0;
  while (a < ours.size() || b < theirs.size()) {
    const std::size_t ea = std::min(ours.find('\n', a), ours.size());
    const std::size_t eb = std::min(theirs.find('\n', b), theirs.size());
    const std::string la = ours.substr(a, ea - a), lb = theirs.substr(b, eb - b);
    if (la != lb) return "library has '" + la + "', object has '" + lb + "'";
    a = ea + 1;
    b = eb + 1;
  }
  return "the texts are equal";
}

// ---- The file: the shared framing, with the object's identity as the header's fields. ----

constexpr library_detail::FileFraming kFraming{std::string_view(kMagic, sizeof kMagic),
                                               DeformationLibrary::kOldestFormatVersion,
                                               DeformationLibrary::kFormatVersion,
                                               /*header_checksum=*/true};

// The header's own fields (between the version and the body length).
struct Header {
  std::uint32_t format_version = 0;
  std::string model_type;
  std::string parameter_text;
  std::uint64_t parameter_hash = 0;
  std::uint32_t num_constraints = 0;
  std::uint32_t num_coordinates = 0;
};

void WriteOptions(const LibraryBuildOptions& o, std::uint64_t samples_drawn, ByteWriter* w) {
  w->U64(o.seed);
  w->U64(samples_drawn);
  w->U32(static_cast<std::uint32_t>(o.neighbors));
  w->F64(o.max_step_displacement);
  w->U8(o.solver.method == SolverOptions::Method::kNewton ? 0 : 1);
  w->F64(o.solver.gradient_tolerance);
  w->U32(static_cast<std::uint32_t>(o.solver.max_iterations));
  w->F64(o.continuation.jump_factor);
  w->F64(o.continuation.max_jump);
}

LibraryBuildOptions ReadOptions(ByteReader* r, std::uint64_t* samples_drawn) {
  LibraryBuildOptions o;
  o.seed = r->U64();
  *samples_drawn = r->U64();
  o.samples = static_cast<int>(std::min<std::uint64_t>(*samples_drawn, 1u << 30));
  o.neighbors = static_cast<int>(r->U32());
  o.max_step_displacement = r->F64();
  o.solver.method =
      r->U8() == 0 ? SolverOptions::Method::kNewton : SolverOptions::Method::kConjugateGradient;
  o.solver.gradient_tolerance = r->F64();
  o.solver.max_iterations = static_cast<int>(r->U32());
  o.continuation.jump_factor = r->F64();
  o.continuation.max_jump = r->F64();
  return o;
}

void WriteCounts(const LibraryBuildSummary& s, ByteWriter* w) {
  w->U64(s.samples);
  w->U64(s.rejected_unstable);
  w->U64(s.rejected_inadmissible);
  w->U64(s.rejected_not_converged);
  w->U64(s.rejected_duplicate);
}

void ReadCounts(ByteReader* r, LibraryBuildSummary* s) {
  s->samples = r->U64();
  s->rejected_unstable = r->U64();
  s->rejected_inadmissible = r->U64();
  s->rejected_not_converged = r->U64();
  s->rejected_duplicate = r->U64();
}

// Reads and checks the framing and the header; returns the body, whose checksum matches.
std::string_view ReadHeader(std::string_view bytes, const std::string& path, Header* h) {
  using library_detail::FrameError;
  using library_detail::FrameFault;
  const std::string file = "library file '" + path + "'";
  try {
    const library_detail::Unframed framed =
        UnframeFile(kFraming, bytes, [h](std::uint32_t, ByteReader& r) {
          h->model_type = r.Text();
          h->parameter_text = r.Text();
          h->parameter_hash = r.U64();
          h->num_constraints = r.U32();
          h->num_coordinates = r.U32();
          return h->parameter_hash == HashBytes(h->parameter_text);
        });
    h->format_version = framed.version;
    return framed.body;
  } catch (const FrameError& e) {
    switch (e.fault) {
      case FrameFault::kShortMark:
        throw std::runtime_error(file + " is truncated: it has only " + std::to_string(e.have) +
                                 " bytes, not even a header");
      case FrameFault::kNoMark:
        throw std::runtime_error("'" + path +
                                 "' is not a deformd deformation library (no DEFORMDL mark)");
      case FrameFault::kVersion:
        throw std::runtime_error(file + " has format version " + std::to_string(e.have) +
                                 "; this deformd reads versions " +
                                 std::to_string(DeformationLibrary::kOldestFormatVersion) + " to " +
                                 std::to_string(DeformationLibrary::kFormatVersion) +
                                 ": rebuild it with 'deformctl precompute'");
      case FrameFault::kHeaderTruncated:
        throw std::runtime_error(file + " is truncated: it ends inside its header (" +
                                 std::to_string(e.have) + " bytes)");
      case FrameFault::kHeaderCorrupt:
        throw std::runtime_error(file + " has a corrupt header (its checksum does not match)");
      case FrameFault::kBodyShort:
        throw std::runtime_error(file + " is truncated: its body has " + std::to_string(e.have) +
                                 " of " + std::to_string(e.want) + " bytes");
      case FrameFault::kBodyLong:
        throw std::runtime_error(file + " is corrupt: " + std::to_string(e.have - e.want) +
                                 " unexpected bytes after its body");
      case FrameFault::kBodyCorrupt:
        throw std::runtime_error(file + " has a corrupt body: checksum " + Hex(e.have) +
                                 " instead of " + Hex(e.want));
    }
    throw;
  }
}

void CheckObject(const Header& h, const ElasticModel& model, const std::string& path) {
  const std::string text = model.ParameterText();
  const std::uint64_t hash = HashBytes(text);
  if (h.model_type != model.type() || h.parameter_hash != hash) {
    std::string why = h.model_type != model.type()
                          ? "the library is for a " + h.model_type + ", the object is a " +
                                std::string(model.type())
                          : "parameter hash " + Hex(h.parameter_hash) + " vs " + Hex(hash) +
                                "; first difference: " + FirstDifference(h.parameter_text, text);
    throw std::runtime_error("library file '" + path +
                             "' was built for another object's parameters: " + why);
  }
  if (static_cast<int>(h.num_constraints) != model.num_constraints() ||
      static_cast<int>(h.num_coordinates) != model.num_coordinates()) {
    throw std::runtime_error("library file '" + path + "' was built for another object: " +
                             std::to_string(h.num_constraints) + " constraints and " +
                             std::to_string(h.num_coordinates) + " coordinates, the object has " +
                             std::to_string(model.num_constraints()) + " and " +
                             std::to_string(model.num_coordinates()));
  }
}

[[noreturn]] void CorruptBody(const std::string& path, const std::string& what) {
  throw std::runtime_error("library file '" + path + "' has a corrupt body: " + what);
}

struct Body {
  LibraryBuildOptions options;
  std::uint64_t samples_drawn = 0;
  LibraryBuildSummary summary;
  std::vector<Deformation> deformations;
  std::vector<DeformationEdge> edges;
  std::vector<RefusedEdge> refused;
};

// Deformation `i` of a body; `before` are the ones already read (the triangles of the previous
// one may be shared, the sample count must be the first one's).
Deformation ReadDeformation(ByteReader& r, std::uint64_t i, const Header& h,
                            const std::vector<Deformation>& before, const std::string& path) {
  Deformation d;
  d.id = static_cast<DeformationId>(i);
  d.sample = r.U64();
  d.branch = static_cast<int>(r.U32());
  d.m = r.Vector();
  d.x = r.Vector();
  if (d.m.size() != static_cast<Eigen::Index>(h.num_constraints) ||
      d.x.size() != static_cast<Eigen::Index>(h.num_coordinates)) {
    CorruptBody(path, "deformation " + std::to_string(i) + " has the wrong size");
  }
  d.energy = r.F64();
  d.strains.max_stretch = r.F64();
  d.strains.max_curvature = r.F64();
  d.strains.stretch_limit = r.F64();
  d.strains.curvature_limit = r.F64();
  d.grasp.X_OA1 = r.Isometry();
  d.grasp.X_OA2 = r.Isometry();
  d.shape.samples.resize(r.Count(24));
  for (auto& p : d.shape.samples) p = r.Point();
  if (r.U8() == 1) {
    d.shape.vertices = d.shape.samples;
  } else {
    d.shape.vertices.resize(r.Count(24));
    for (auto& p : d.shape.vertices) p = r.Point();
  }
  if (r.U8() == 1) {
    if (i == 0) CorruptBody(path, "the first deformation has no triangles of its own");
    d.shape.triangles = before.back().shape.triangles;
  } else {
    d.shape.triangles.resize(r.Count(12));
    for (auto& t : d.shape.triangles) {
      for (int k = 0; k < 3; ++k) t[k] = static_cast<int>(r.U32());
    }
  }
  for (const auto& t : d.shape.triangles) {
    if ((t.array() < 0).any() || (t.array() >= static_cast<int>(d.shape.vertices.size())).any()) {
      CorruptBody(path, "deformation " + std::to_string(i) + " has a triangle out of range");
    }
  }
  if (i > 0 && d.shape.samples.size() != before.front().shape.samples.size()) {
    CorruptBody(path, "deformation " + std::to_string(i) + " has another sample count");
  }
  const Eigen::Vector3d lo = r.Point(), hi = r.Point();
  d.shape.bounds = Box3(lo, hi);
  d.shape.UpdateBlocks();
  return d;
}

// Decodes a body whose checksum has been verified; still checks every size and index, so a
// damaged file can never index out of range.
Body DecodeBody(std::string_view bytes, const Header& h, const std::string& path) {
  Body body;
  ByteReader r(bytes);
  try {
    body.options = ReadOptions(&r, &body.samples_drawn);
    ReadCounts(&r, &body.summary);
    const std::uint64_t n = r.Count(1);
    body.deformations.reserve(n);
    for (std::uint64_t i = 0; i < n; ++i) {
      body.deformations.push_back(ReadDeformation(r, i, h, body.deformations, path));
    }
    body.edges.resize(r.Count(h.format_version >= 2 ? 29 : 28));
    for (DeformationEdge& e : body.edges) {
      e.a = r.U32();
      e.b = r.U32();
      e.steps = static_cast<int>(r.U32());
      e.max_step_displacement = r.F64();
      e.distance = r.F64();
      if (e.a >= n || e.b >= n || e.a >= e.b || e.steps < 1) {
        CorruptBody(path, "an edge joins deformations that are not in the library");
      }
      if (h.format_version >= 2 && r.U8() == 1) {
        const std::uint64_t count = static_cast<std::uint64_t>(e.steps) - 1;
        const std::uint64_t state_bytes = 8 * std::max<std::uint64_t>(h.num_coordinates, 1);
        if (count > r.remaining() / state_bytes) {
          throw OutOfBytes("an edge's states run past the end");
        }
        e.states.resize(count);
        for (Eigen::VectorXd& x : e.states) {
          x.resize(h.num_coordinates);
          r.F64s(x.data(), static_cast<std::size_t>(x.size()));
        }
      }
    }
    body.refused.resize(r.Count(9));
    for (RefusedEdge& e : body.refused) {
      e.a = r.U32();
      e.b = r.U32();
      const std::uint8_t reason = r.U8();
      if (e.a >= n || e.b >= n || reason > 3) CorruptBody(path, "a refused edge is malformed");
      e.reason = static_cast<EdgeRefusal>(reason);
    }
    if (r.remaining() != 0) CorruptBody(path, "bytes left over after the last record");
  } catch (const OutOfBytes& e) {
    CorruptBody(path, std::string("a record runs past its end (") + e.what() + ")");
  }
  LibraryBuildSummary& s = body.summary;
  s.kept = body.deformations.size();
  s.edges_made = body.edges.size();
  for (const RefusedEdge& e : body.refused) CountRefusal(e.reason, &s);
  return body;
}

// Deformation `d` of a body, after `previous` (null for the first): their triangles may be shared.
void WriteDeformation(const Deformation& d, const Deformation* previous, ByteWriter* body) {
  body->U64(d.sample);
  body->U32(static_cast<std::uint32_t>(d.branch));
  body->Vector(d.m);
  body->Vector(d.x);
  body->F64(d.energy);
  body->F64(d.strains.max_stretch);
  body->F64(d.strains.max_curvature);
  body->F64(d.strains.stretch_limit);
  body->F64(d.strains.curvature_limit);
  body->Isometry(d.grasp.X_OA1);
  body->Isometry(d.grasp.X_OA2);
  body->U64(d.shape.samples.size());
  for (const auto& p : d.shape.samples) body->Point(p);
  // Plates mesh their surface samples: then the vertices are not stored twice.
  const bool vertices_are_samples = d.shape.vertices == d.shape.samples;
  body->U8(vertices_are_samples ? 1 : 0);
  if (!vertices_are_samples) {
    body->U64(d.shape.vertices.size());
    for (const auto& p : d.shape.vertices) body->Point(p);
  }
  // Meshes of one model usually share their triangles: store them once in a run.
  const bool same = previous != nullptr && previous->shape.triangles == d.shape.triangles;
  body->U8(same ? 1 : 0);
  if (!same) {
    body->U64(d.shape.triangles.size());
    for (const auto& t : d.shape.triangles) {
      body->U32(static_cast<std::uint32_t>(t[0]));
      body->U32(static_cast<std::uint32_t>(t[1]));
      body->U32(static_cast<std::uint32_t>(t[2]));
    }
  }
  body->Point(d.shape.bounds.min());
  body->Point(d.shape.bounds.max());
}

}  // namespace

std::string DeformationLibrary::Serialize(std::uint32_t version) const {
  DEFORMD_REQUIRE(version >= kOldestFormatVersion && version <= kFormatVersion,
                  "this deformd writes library format versions " +
                      std::to_string(kOldestFormatVersion) + " to " +
                      std::to_string(kFormatVersion) + ", not " + std::to_string(version));
  ByteWriter body;
  WriteOptions(options_, samples_drawn_, &body);
  WriteCounts(summary_, &body);
  body.U64(deformations_.size());
  const Deformation* previous = nullptr;
  for (const Deformation& d : deformations_) {
    WriteDeformation(d, previous, &body);
    previous = &d;
  }
  body.U64(edges_.size());
  for (const DeformationEdge& e : edges_) {
    body.U32(e.a);
    body.U32(e.b);
    body.U32(static_cast<std::uint32_t>(e.steps));
    body.F64(e.max_step_displacement);
    body.F64(e.distance);
    if (version >= 2) {
      const bool stored = e.states_stored();
      body.U8(stored ? 1 : 0);
      if (stored) {
        for (const Eigen::VectorXd& x : e.states) {
          body.F64s(x.data(), static_cast<std::size_t>(x.size()));
        }
      }
    }
  }
  body.U64(refused_.size());
  for (const RefusedEdge& e : refused_) {
    body.U32(e.a);
    body.U32(e.b);
    body.U8(static_cast<std::uint8_t>(e.reason));
  }

  ByteWriter fields;
  const std::string text = model_->ParameterText();
  fields.Text(model_->type());
  fields.Text(text);
  fields.U64(HashBytes(text));
  fields.U32(static_cast<std::uint32_t>(model_->num_constraints()));
  fields.U32(static_cast<std::uint32_t>(model_->num_coordinates()));
  return library_detail::FrameFile(kFraming, version, fields.bytes(), body.bytes());
}

void DeformationLibrary::Save(const std::string& path, WriteFault fault) const {
  WriteFileAtomically(path, Serialize(), fault);
}

DeformationLibrary DeformationLibrary::Load(const std::string& path,
                                            std::shared_ptr<const ElasticModel> model) {
  return Parse(ReadWholeFile(path), path, std::move(model));
}

DeformationLibrary DeformationLibrary::Parse(const std::string& bytes, const std::string& path,
                                             std::shared_ptr<const ElasticModel> model) {
  DeformationLibrary library(std::move(model));
  Header h;
  const std::string_view body_bytes = ReadHeader(bytes, path, &h);
  CheckObject(h, *library.model_, path);
  Body body = DecodeBody(body_bytes, h, path);
  library.options_ = body.options;
  library.samples_drawn_ = body.samples_drawn;
  library.summary_ = body.summary;
  library.deformations_ = std::move(body.deformations);
  library.edges_ = std::move(body.edges);
  library.refused_ = std::move(body.refused);
  library.RebuildAdjacency();
  return library;
}

LibraryFileInfo ReadLibraryInfo(const std::string& path) {
  const std::string bytes = ReadWholeFile(path);
  Header h;
  const Body body = DecodeBody(ReadHeader(bytes, path, &h), h, path);
  LibraryFileInfo info;
  info.format_version = h.format_version;
  info.model_type = h.model_type;
  info.parameter_text = h.parameter_text;
  info.parameter_hash = h.parameter_hash;
  info.file_bytes = bytes.size();
  info.num_constraints = static_cast<int>(h.num_constraints);
  info.num_coordinates = static_cast<int>(h.num_coordinates);
  info.options = body.options;
  info.summary = body.summary;
  info.num_deformations = body.deformations.size();
  info.num_edges = body.edges.size();
  return info;
}

}  // namespace deformd::planner
