// Save and Load of RoadmapPlanner: a versioned, checksummed file written atomically, in the
// framing and byte codec the library file shares (planner/src) and its atomic write.
#include <algorithm>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "../byte_codec.h"
#include "../file_framing.h"
#include "deformd/planner/library/checksum.h"
#include "deformd/planner/library/library_file.h"
#include "deformd/planner/roadmap/roadmap_planner.h"

namespace deformd::planner {
namespace {

using library_detail::ByteReader;
using library_detail::ByteWriter;

constexpr char kMagic[8] = {'D', 'E', 'F', 'O', 'R', 'M', 'D', 'R'};
// 2 adds the walked library deformation paths, 3 the witnesses of blocked items (older files still
// load, without them: their blocked items re-open when a freed box meets their cells), 4 the map
// the roadmap was checked in, with its hash, so that the two are written in one atomic rename
// (a file before 4 loads without a map: every check is then redone), 5 before the map the
// placement origin boxes when there are several (a file before 5 was grown in one box).
constexpr std::uint32_t kVersion = 5;
// mark | u32 version | u64 body length | u64 body FNV-1a | body: no header fields of its own.
constexpr library_detail::FileFraming kFraming{std::string_view(kMagic, sizeof kMagic), 1, kVersion,
                                               /*header_checksum=*/false};

// Which library a roadmap belongs to: the object's parameters and every deformation's m.
std::uint64_t LibraryFingerprint(const DeformationLibrary& library) {
  ByteWriter w;
  w.Text(library.model().ParameterText());
  w.U64(library.num_deformations());
  w.U64(library.num_edges());
  for (const Deformation& d : library.deformations()) w.Vector(d.m);
  for (const DeformationEdge& e : library.edges()) {
    w.U32(e.a);
    w.U32(e.b);
  }
  return HashBytes(w.bytes());
}

void WriteBox(ByteWriter& w, const Box3& b) {
  w.Point(b.min());
  w.Point(b.max());
}
Box3 ReadBox(ByteReader& r) {
  const Eigen::Vector3d lo = r.Point();
  const Eigen::Vector3d hi = r.Point();
  return Box3(lo, hi);
}

}  // namespace

// Over 80 lines: the format's fields in file order, each section where its version added it.
void RoadmapPlanner::Save(const std::string& path, std::string_view map) const {
  ByteWriter body;
  body.U64(LibraryFingerprint(library_));
  WriteBox(body, bounds_.workspace);
  WriteBox(body, bounds_.origin);
  body.Point(bounds_.rpy_min);
  body.Point(bounds_.rpy_max);
  body.F64(resolution_);
  body.F64(check_step_);
  body.F64(graph_->cells().cell_size());
  body.U64(map_version_);
  body.U64(seed_);
  std::ostringstream rng;
  rng << rng_;
  body.Text(rng.str());
  // Query deformations and their continuations (library paths are recomputed on demand).
  const std::size_t nl = deformations_.num_library();
  body.U64(deformations_.size() - nl);
  for (std::size_t i = nl; i < deformations_.size(); ++i) {
    body.Vector(deformations_.at(static_cast<std::uint32_t>(i)).m);
    body.Vector(deformations_.at(static_cast<std::uint32_t>(i)).x);
  }
  const std::size_t np = library_.num_edges();
  body.U64(deformations_.num_paths() - np);
  for (std::size_t i = np; i < deformations_.num_paths(); ++i) {
    const DeformationPath& p = deformations_.path(static_cast<std::uint32_t>(i));
    body.U32(p.a);
    body.U32(p.b);
    // A join not walked yet, or that could not be walked, is saved without states: walked (again,
    // deterministically) when an edge needs it.
    const std::size_t states = p.prepared && p.valid ? p.x.size() : 0;
    body.U64(states);
    for (std::size_t k = 0; k < states; ++k) {
      body.Vector(p.m[k]);
      body.Vector(p.x[k]);
    }
  }
  body.U64(graph_->nodes().size());
  for (std::uint32_t n = 0; n < graph_->nodes().size(); ++n) {
    body.U32(graph_->nodes()[n].deformation);
    body.Isometry(graph_->nodes()[n].X_WO);
    body.U8(static_cast<std::uint8_t>(graph_->nodes()[n].state));
    const auto& cells = graph_->cells().cells_of(ItemId::Node(n).Dense());
    body.U64(cells.size());
    for (CellKey c : cells) body.U64(c);
  }
  body.U64(graph_->edges().size());
  for (std::uint32_t e = 0; e < graph_->edges().size(); ++e) {
    const Edge& edge = graph_->edges()[e];
    body.U32(edge.a);
    body.U32(edge.b);
    body.U64(static_cast<std::uint64_t>(edge.path + 1));
    body.U64(edge.via.size());
    for (const Pose& X : edge.via) body.Isometry(X);
    body.U8(static_cast<std::uint8_t>(edge.state));
    body.U8(edge.broken ? 1 : 0);
    const auto& cells = graph_->cells().cells_of(ItemId::Edge(e).Dense());
    body.U64(cells.size());
    for (CellKey c : cells) body.U64(c);
  }
  // The library deformation paths this roadmap walked, so a loaded roadmap does not solve their
  // equilibria again (EdgeStates would reproduce them bit for bit, at the price of the solves).
  std::vector<std::uint32_t> walked;
  for (std::uint32_t i = 0; i < np; ++i) {
    const DeformationPath& p = deformations_.path(i);
    if (p.prepared && p.valid) walked.push_back(i);
  }
  body.U64(walked.size());
  for (std::uint32_t i : walked) {
    const DeformationPath& p = deformations_.path(i);
    body.U32(i);
    body.U64(p.x.size());
    for (std::size_t k = 0; k < p.x.size(); ++k) {
      body.Vector(p.m[k]);
      body.Vector(p.x[k]);
    }
  }
  // Where each blocked edge collided (checked first when a map change re-opens it).
  std::vector<std::uint32_t> hits;
  for (std::uint32_t e = 0; e < graph_->edges().size(); ++e) {
    if (graph_->edges()[e].hit != std::numeric_limits<std::uint32_t>::max()) hits.push_back(e);
  }
  body.U64(hits.size());
  for (std::uint32_t e : hits) {
    body.U32(e);
    body.U32(graph_->edges()[e].hit);
  }
  // The witness of each blocked item's collision (what a map change must free to re-open it).
  std::vector<std::uint32_t> witnessed;
  for (const auto& [dense, box] : graph_->witnesses()) {  // stored by ItemId::Dense.
    const ItemId item = ItemId::FromDense(dense);
    const std::uint32_t i = item.index;
    const bool blocked =
        item.is_node()
            ? i < graph_->nodes().size() && graph_->nodes()[i].state == CheckState::kBlocked
            : i < graph_->edges().size() && graph_->edges()[i].state == CheckState::kBlocked;
    if (blocked) witnessed.push_back(dense);
  }
  std::sort(witnessed.begin(), witnessed.end());
  body.U64(witnessed.size());
  for (std::uint32_t item : witnessed) {
    body.U32(item);
    WriteBox(body, graph_->witnesses().at(item));
  }
  body.U64(bounds_.origin_boxes.size());
  for (const Box3& b : bounds_.origin_boxes) WriteBox(body, b);
  // The map the checks above hold for (opaque here: the caller's encoding), and its hash.
  body.U64(HashBytes(map));
  body.Text(map);
  WriteFileAtomically(path, library_detail::FrameFile(kFraming, kVersion, {}, body.bytes()));
}

std::unique_ptr<RoadmapPlanner> RoadmapPlanner::Load(const std::string& path,
                                                     const DeformationLibrary& library,
                                                     const PlacementBounds& bounds,
                                                     const RoadmapOptions& options,
                                                     std::string* map) {
  return Parse(ReadWholeFile(path), path, library, bounds, options, map);
}

// Over 80 lines: the format's fields in file order, each section where its version added it.
std::unique_ptr<RoadmapPlanner> RoadmapPlanner::Parse(
    std::string_view bytes, const std::string& path, const DeformationLibrary& library,
    const PlacementBounds& bounds, const RoadmapOptions& options, std::string* map) {
  if (map) map->clear();
  auto fail = [&](const std::string& why) {
    return std::runtime_error("roadmap " + path + ": " + why);
  };
  library_detail::Unframed framed;
  try {
    framed = library_detail::UnframeFile(kFraming, bytes);
  } catch (const library_detail::FrameError& e) {
    using library_detail::FrameFault;
    switch (e.fault) {
      case FrameFault::kShortMark:
      case FrameFault::kNoMark:
        throw fail("not a deformd roadmap file");
      case FrameFault::kVersion:
        throw fail("format version " + std::to_string(e.have) + ", this deformd reads " +
                   std::to_string(kVersion));
      case FrameFault::kHeaderTruncated:
        throw fail(std::string("truncated: ") + e.what());
      case FrameFault::kBodyShort:
      case FrameFault::kBodyLong:
        throw fail("truncated (" + std::to_string(e.have) + " of " + std::to_string(e.want) +
                   " body bytes)");
      case FrameFault::kHeaderCorrupt:  // never: no header checksum, no header fields.
      case FrameFault::kBodyCorrupt:
        throw fail("corrupt (checksum mismatch)");
    }
    throw;
  }
  const std::uint32_t version = framed.version;
  try {
    ByteReader r(framed.body);
    if (r.U64() != LibraryFingerprint(library)) {
      throw fail("made for another deformation library");
    }
    PlacementBounds saved;
    saved.workspace = ReadBox(r);
    saved.origin = ReadBox(r);
    saved.rpy_min = r.Point();
    saved.rpy_max = r.Point();
    if (!saved.workspace.isApprox(bounds.workspace) || !saved.origin.isApprox(bounds.origin) ||
        !saved.rpy_min.isApprox(bounds.rpy_min) || !saved.rpy_max.isApprox(bounds.rpy_max)) {
      throw fail("made for other placement bounds");
    }
    const double resolution = r.F64();
    const double check_step = r.F64();
    const double cell_size = r.F64();
    RoadmapOptions o = options;
    o.check_step = check_step;
    o.cell_size = cell_size;
    const std::uint64_t map_version = r.U64();
    const std::uint64_t seed = r.U64();
    auto planner = std::make_unique<RoadmapPlanner>(library, bounds, o, resolution, seed);
    std::istringstream rng(r.Text());
    rng >> planner->rng_;
    planner->map_version_ = map_version;
    // Every state is of the library's model, finite: shapes are computed from them.
    const auto nc = static_cast<Eigen::Index>(library.model().num_constraints());
    const auto nx = static_cast<Eigen::Index>(library.model().num_coordinates());
    auto state = [&](Eigen::Index size, const char* what) {
      Eigen::VectorXd v = r.Vector();
      if (v.size() != size || !v.allFinite()) {
        throw fail(std::string("a saved ") + what + " has " + std::to_string(v.size()) +
                   " values (the model has " + std::to_string(size) + ") or one not finite");
      }
      return v;
    };
    auto check_state = [&](std::uint8_t v) {
      if (v > static_cast<std::uint8_t>(CheckState::kBlocked)) {
        throw fail("a check state of " + std::to_string(v) + " (0 to 2 are known)");
      }
      return static_cast<CheckState>(v);
    };
    const std::uint64_t nq = r.Count(8);
    for (std::uint64_t i = 0; i < nq; ++i) {
      const Eigen::VectorXd m = state(nc, "constraint");
      const Eigen::VectorXd x = state(nx, "deformation");
      planner->deformations_.AddQueryDeformation(m, x);
    }
    const std::size_t nd = planner->deformations_.size();
    const std::uint64_t npaths = r.Count(8);
    for (std::uint64_t i = 0; i < npaths; ++i) {
      const std::uint32_t a = r.U32(), b = r.U32();
      if (a >= nd || b >= nd) throw fail("a deformation path names a missing deformation");
      const std::uint64_t n = r.Count(16);
      std::vector<Eigen::VectorXd> ms, xs;
      for (std::uint64_t k = 0; k < n; ++k) {
        ms.push_back(state(nc, "constraint"));
        xs.push_back(state(nx, "deformation"));
      }
      planner->deformations_.RestoreQueryPath(a, b, std::move(ms), std::move(xs));
    }
    // Items are added unchecked, and settled once the file has said all it holds of them.
    std::vector<Verdict> node_verdicts, edge_verdicts;
    const std::uint64_t nn = r.Count(8);
    for (std::uint64_t i = 0; i < nn; ++i) {
      const std::uint32_t d = r.U32();
      if (d >= nd) throw fail("a node names a missing deformation");
      const Pose X = r.Isometry();
      if (!X.matrix().allFinite()) throw fail("a node's placement is not finite");
      Verdict v;
      v.state = check_state(r.U8());
      v.cells.resize(r.Count(8));
      for (CellKey& c : v.cells) c = r.U64();
      planner->AddNode(d, X);
      node_verdicts.push_back(std::move(v));
    }
    const std::uint64_t ne = r.Count(8);
    for (std::uint64_t i = 0; i < ne; ++i) {
      const std::uint32_t a = r.U32(), b = r.U32();
      const std::int64_t p = static_cast<std::int64_t>(r.U64()) - 1;
      if (a >= nn || b >= nn || p < -1 ||
          p >= static_cast<std::int64_t>(planner->deformations_.num_paths())) {
        throw fail("an edge names a missing node or deformation path");
      }
      std::vector<Pose> via(r.Count(96));
      for (Pose& X : via) {
        X = r.Isometry();
        if (!X.matrix().allFinite()) throw fail("an edge's placement is not finite");
      }
      planner->AddEdge(a, b, std::move(via), p);
      Verdict v;
      v.state = check_state(r.U8());
      v.broken = r.U8() != 0;
      v.cells.resize(r.Count(8));
      for (CellKey& c : v.cells) c = r.U64();
      edge_verdicts.push_back(std::move(v));
    }
    if (version >= 2) {
      const std::uint64_t nwalked = r.Count(12);
      for (std::uint64_t i = 0; i < nwalked; ++i) {
        const std::uint32_t p = r.U32();
        if (p >= library.num_edges()) throw fail("a walked path names a missing library edge");
        const std::uint64_t n = r.Count(16);
        if (n < 2) throw fail("a walked path has fewer than two states");
        std::vector<Eigen::VectorXd> ms, xs;
        for (std::uint64_t k = 0; k < n; ++k) {
          ms.push_back(state(nc, "constraint"));
          xs.push_back(state(nx, "deformation"));
        }
        planner->deformations_.RestoreLibraryPath(p, std::move(ms), std::move(xs));
      }
      const std::uint64_t nhits = r.Count(8);
      for (std::uint64_t i = 0; i < nhits; ++i) {
        const std::uint32_t e = r.U32();
        if (e >= ne) throw fail("a collision hint names a missing edge");
        edge_verdicts[e].hit = r.U32();
      }
    }
    if (version >= 3) {
      const std::uint64_t nwitnessed = r.Count(52);
      for (std::uint64_t i = 0; i < nwitnessed; ++i) {
        const ItemId item = ItemId::FromDense(r.U32());
        if (item.index >= (item.is_node() ? nn : ne)) {
          throw fail("a witness names a missing node or edge");
        }
        const Box3 witness = ReadBox(r);
        if (witness.isEmpty()) throw fail("a witness box is empty");
        (item.is_node() ? node_verdicts : edge_verdicts)[item.index].witness = witness;
      }
    }
    for (std::uint32_t n = 0; n < nn; ++n) {
      planner->graph_->Settle(ItemId::Node(n), std::move(node_verdicts[n]));
    }
    for (std::uint32_t e = 0; e < ne; ++e) {
      planner->graph_->Settle(ItemId::Edge(e), std::move(edge_verdicts[e]));
    }
    std::vector<Box3> origin_boxes;
    if (version >= 5) {
      const std::uint64_t nboxes = r.Count(48);
      for (std::uint64_t i = 0; i < nboxes; ++i) origin_boxes.push_back(ReadBox(r));
    }
    // One box, listed or not, is the covering box compared above.
    const std::vector<Box3>& given = bounds.origin_boxes;
    const bool one_box = origin_boxes.size() <= 1 && given.size() <= 1;
    bool same = origin_boxes.size() == given.size();
    for (std::size_t i = 0; same && i < given.size(); ++i) {
      same = origin_boxes[i].isApprox(given[i]);
    }
    if (!one_box && !same) throw fail("made for other placement bounds");
    if (version >= 4) {
      const std::uint64_t hash = r.U64();
      std::string saved = r.Text();
      if (HashBytes(saved) != hash) throw fail("its map does not match the map's hash");
      if (map) *map = std::move(saved);
    }
    if (r.remaining() != 0) throw fail("trailing bytes after the roadmap");
    return planner;
  } catch (const library_detail::OutOfBytes& e) {
    throw fail(std::string("truncated: ") + e.what());
  }
}

}  // namespace deformd::planner
