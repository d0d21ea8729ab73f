#pragma once
// Mission planning (paper section II-B1, docs/formats.md#mission): the order in which to cover
// the surfaces and the entry/exit point on each, minimising the weighted transit distance
// (`transit`, paper eq. 1) or transit plus coverage path length (`total`).
//
// Frames: everything in the world frame W, metres. The metric is
// d(p, q) = sqrt(sum_k w_k (p_k - q_k)^2) with w = `weights` (each > 0).

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "sweep/core/cancel.h"
#include "sweep/core/expected.h"
#include "sweep/geometry/types.h"
#include "sweep/planner/formats.h"

namespace sweep::planner {

enum class Objective { kTransit, kTotal };

/// The most surfaces one mission instance may have (the exact solver proves tens to hundreds).
inline constexpr std::size_t kMaxMissionSurfaces = 1000;

/// A surface: a planar polygon (with holes; may be non-convex) or a triangle mesh.
struct MissionSurface {
  std::string id;
  bool is_mesh = false;
  geometry::Polygon3 polygon;   ///< used when !is_mesh
  geometry::TriangleMesh mesh;  ///< used when is_mesh
  std::string mesh_file;        ///< where the mesh came from ("" = inline); informational
};

struct MissionInstance {
  geometry::Vec3 start = geometry::Vec3::Zero();   ///< end effector's current position p_WE
  geometry::Vec3 weights = geometry::Vec3::Ones(); ///< diagonal of the metric, each > 0
  Objective objective = Objective::kTransit;
  double sensor_width = 0.05;                      ///< m, for the `total` objective's paths
  /// m; coverage paths keep this far above the floor z = 0 on steep surfaces
  /// (CoverageOptions::floor_clearance; 0: off). Optional in JSON, written when > 0.
  double floor_clearance = 0;
  std::vector<MissionSurface> surfaces;
};

struct MissionOptions {
  std::string solver = "exact";  ///< "exact" | "paper-milp"
  double time_limit_s = 10.0;    ///< > 0
  std::uint64_t seed = 1;
  /// Throws sweep::Error listing every problem (unknown solver, time limit <= 0 or not finite).
  void Validate() const;
};

/// Live progress: best plan cost, proven lower bound, gap = |cost - bound| / |cost|, seconds.
struct MissionProgress {
  double incumbent = 0, lower_bound = 0, gap = 0, elapsed_s = 0;
};

/// One visited surface: entry and exit points on it (W, m) and its coverage path length
/// (0 for the `transit` objective, where the path is not part of the cost).
struct MissionStep {
  std::string surface;
  geometry::Vec3 entry = geometry::Vec3::Zero(), exit = geometry::Vec3::Zero();
  double path_length = 0;
  int variant = -1;  ///< index of the coverage variant used (`total`), -1 for `transit`
  std::string variant_name;  ///< its name from the coverage stage ("dir<deg>deg-<corner>[-round-holes]", "geodesic-<source>"), `total` only
  bool reversed = false;     ///< `total`: the variant is flown from its end to its start
};

struct MissionResult {
  std::string status;     ///< "optimal" | "feasible" | "infeasible" | "error"
  std::string solver, objective;
  geometry::Vec3 start = geometry::Vec3::Zero(), weights = geometry::Vec3::Ones();
  double cost = 0, lower_bound = 0, gap = 0, seconds = 0;
  std::vector<MissionStep> sequence;
  std::string method;        ///< what produced the plan (held-karp, branch-and-cut, local-search, cbc)
  std::string bound_method;  ///< what produced the bound
  bool milp_proven = false;  ///< paper-milp: CBC proved its (linearised) MILP optimal
  double milp_objective = 0; ///< paper-milp: the linearised objective value
};

/// Parses a sweep.mission.v1 document; mesh file names are relative to `base_dir`, and refused
/// when `base_dir` is empty (a request from the network names no host files). Accepts
/// inline meshes {"id", "mesh": {"vertices": [[x,y,z]...], "faces": [[i,j,k]...]}} too.
/// Throws sweep::Error naming the field (missing start, NaN, polygon < 3 vertices or not planar,
/// duplicate ids, empty surfaces, unknown format/objective, weights <= 0, missing mesh file).
MissionInstance MissionInstanceFromJson(const Json& j, const std::string& base_dir);
/// Loads an instance file (errors name the file).
MissionInstance LoadMissionInstance(const std::string& path);
/// Checks an instance built in code; throws like MissionInstanceFromJson.
void ValidateMissionInstance(const MissionInstance& instance);
/// The instance as sweep.mission.v1 (meshes inline).
Json ToJson(const MissionInstance& instance);
/// sweep.mission_result.v1 exactly per docs/formats.md#mission-result (plus the extra fields above).
Json ToJson(const MissionResult& result);
/// Parses sweep.mission_result.v1; throws sweep::Error naming the field.
MissionResult MissionResultFromJson(const Json& j);

using MissionProgressFn = std::function<void(const MissionProgress&)>;

/// Plans the mission. Solvers:
///  - "exact": exact weighted set distances between surfaces (and from the start, closest
///    points from geometry::MeshDistanceTree), then mission::Solve (local search incumbent,
///    Held-Karp DP up to 16 surfaces, CBC branch-and-cut with lazy subtour cuts up to ~200,
///    1-tree Lagrangian bound + local search above).
///  - "paper-milp": the paper's MILP (mission/paper_milp.h), `transit` and polygons only;
///    its cost is recomputed as the true weighted distance of its points (snapped onto the
///    real surfaces), its bound is CBC's bound of the linearised MILP (a valid lower bound).
/// Objective `total` (exact only): each surface's path variants from planner::CoverageVariants
/// (sensor_width lanes; each variant also flown reversed), a generalised TSP over them; the
/// bound is proven for that set of variants. Coverage errors name the surface.
/// Every plan is re-checked (each surface once, entry/exit on their surfaces within 1e-6 m,
/// cost recomputed from the sequence) before it is returned; a plan failing it is kInternal.
/// Throws sweep::Error for bad input (instance or options). Returns kTimeLimit / kCancelled
/// when stopped before any plan exists (exact: only if stopped while computing distances;
/// paper-milp: CBC found no integer solution).
Expected<MissionResult> PlanMission(const MissionInstance& instance, const MissionOptions& options,
                                    const StopCondition& stop, const MissionProgressFn& progress = {});

std::string ToString(Objective o);
/// "transit" | "total"; throws sweep::Error naming `field` otherwise.
Objective ObjectiveFromString(const std::string& s, const std::string& field = "objective");

}  // namespace sweep::planner
