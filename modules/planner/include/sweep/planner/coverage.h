#pragma once
// Coverage path of one surface (docs/formats.md#path, sweep.path.v1): the surface model
// (surface module) and the boustrophedon path and measure (coverage module) wired together.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "sweep/coverage/coverage.h"
#include "sweep/geometry/surface_map.h"
#include "sweep/geometry/types.h"
#include "sweep/planner/formats.h"

namespace sweep::planner {

/// Options of a coverage plan (SI units).
struct CoverageOptions {
  double width = 0.05;      ///< sensor footprint width w (m): covered within w/2 of the path
  double overlap = 0.0;     ///< fraction of w neighbouring lanes overlap, [0, 1)
  double standoff = 0.0;    ///< tool tip at p + standoff n (m), >= 0
  /// "default" (hinge unfolding / LSCM, lanes spaced by the measured distortion) or "paper"
  /// (the paper's projection flattening and lanes w apart in its plane, for comparison)
  std::string flattening = "default";
  std::uint64_t seed = 1;   ///< coverage-measure sampling seed
  double samples_per_m2 = 1e6;  ///< coverage-measure sample density (1e6: ~1 mm spacing)
  int max_samples = 2000000;
  std::optional<geometry::Vec3> viewpoint;  ///< open surfaces: normals towards this point (e.g. the camera)
  bool measure = true;      ///< false: skip the coverage measure (coverage, max_gap, ... stay 0)
  /// Work whose estimated path (area / lane spacing / waypoint spacing) exceeds this many
  /// waypoints is refused before it is done (exit 2, the estimate and its figures named).
  long max_waypoints = 500000;
  /// The floor is z = 0 (the robot's world frame). A tool held along the normal of a steep
  /// surface (more than 30 degrees from horizontal) cannot come closer to the floor than its
  /// own radius without touching it: waypoints there are moved up along the surface to at least
  /// this height (m) before the path is measured, so the footprint covers what lies below as far
  /// as it reaches and the coverage figure says what is left. 0: off (scans whose frame has
  /// no floor at z = 0, e.g. a camera's).
  double floor_clearance = 0.0;
  /// Which of the surface's path variants (CoveragePath::variants, shortest first) the
  /// waypoints follow: 0, the shortest, unless a mission's `total` objective chose another (its
  /// step's `variant`). An index the surface has no variant for is an error naming how many it has.
  int variant = 0;
  /// Every problem at once (empty when valid).
  std::vector<std::string> Validate() const;
};

/// The number of waypoints a coverage path over `area` m^2 will have with these options, estimated
/// before planning (lanes w (1 - overlap) apart, waypoints about 0.45 w apart along them). Every
/// stage that plans coverage checks it against max_waypoints first.
double EstimateCoverageWaypoints(double area, const CoverageOptions& o);

/// One waypoint: p on the surface (world frame, m), n the unit normal out of the material.
struct Waypoint {
  geometry::Vec3 p, n;
  bool lift = false;  ///< the tool lifts off the surface before this waypoint (a new piece)
};

/// A path variant (sweep direction x start corner) for mission planning's `total` objective:
/// the path runs from `start` to `end` with 3D length `length`; it may also be flown reversed
/// (from `end` to `start`) at the same length.
struct PathVariant {
  std::string name;            ///< "dir<deg>deg-<corner>[-round-holes]" (or "geodesic-<source>") of the first (largest) chart
  double length = 0;           ///< 3D length of the whole path (m)
  geometry::Vec3 start = geometry::Vec3::Zero(), end = geometry::Vec3::Zero();  ///< on the surface (W, m)
};

/// sweep.path.v1 plus diagnostics. variants[options.variant] is the returned path (waypoints).
struct CoveragePath {
  std::string surface;
  double sensor_width = 0, standoff = 0, length = 0, area = 0, coverage = 0, coverage_paper = 0, max_gap = 0,
         seconds = 0;
  std::vector<Waypoint> waypoints;
  std::vector<PathVariant> variants;
  // extra fields
  double overlap = 0;
  double length_ratio = 0;      ///< length / (area / sensor_width)
  double mean_passes = 0;       ///< mean distinct passes over covered samples
  double multi_pass_fraction = 0;
  std::string flattening;       ///< method used: hinge, lscm, paper, plane
  std::string surface_kind;     ///< disk, tube, closed, polygon
  double max_stretch = 1, min_stretch = 1;  ///< extreme singular values of the flattening's d p3 / d uv
  int cells = 0, lanes = 0, samples = 0;
  int charts = 1;               ///< flattened charts the surface was split into
  int pieces = 1;               ///< connected pieces of the surface the path covers (joined by lifts)
  // Judged on input points (a point cloud or a stored selection): -1 when judged on a mesh.
  double model_fraction = -1;   ///< fraction of the input points within w/4 of the planner's mesh
  double mesh_coverage = -1;    ///< the footprint measure on the planner's mesh, for comparison
  int input_points = 0, uncovered_points = 0;
};

/// One chart of a multi-chart path, in the order the path visits them: its sweep variant and
/// whether it is flown from its end.
struct ChartStep {
  std::size_t chart = 0;
  int variant = 0;
  bool reversed = false;
};
/// Up to this many charts OrderCharts is exact.
constexpr std::size_t kExactChartOrder = 12;
/// The order in which PlanCoverage joins a surface's charts (chart 0 first, in its variant
/// `first`), each with its variant and direction: the one whose straight-line joins (exit to
/// next entry) are shortest in all, a generalised TSP over the charts' variants solved exactly
/// by the mission module's Held-Karp for up to kExactChartOrder charts; above that, greedily the
/// nearest unvisited chart's variant in either direction. The joins are then routed on the
/// surface. (Before 2026-12-24 always greedily.) `pieces` (empty: all 0) gives each chart's
/// connected piece of the surface: a join between pieces is a lift of the tool (a transfer of
/// the robot) and costs kLiftPenalty more, so that each piece is finished before the next.
std::vector<ChartStep> OrderCharts(const std::vector<coverage::SweepPlan>& plans, int first,
                                   const std::vector<int>& pieces = {});
/// The extra cost of a join between two pieces in OrderCharts (m): more than any join within
/// a surface, so that the fewest lifts come first.
constexpr double kLiftPenalty = 1000.0;

/// What PlanCoverage saw and built, for pictures and tests.
struct CoverageDiagnostics {
  std::vector<geometry::SurfaceMap> maps;    ///< the flattened, cut charts (largest first)
  std::vector<coverage::SweepPlan> plans;    ///< one per chart
  geometry::TriangleMesh surface;            ///< the true (cleaned, oriented, uncut) surface the measure samples
  std::vector<coverage::PathPoint> path;     ///< the path's points (uv and lane valid on chart paths only)
  coverage::CoverageReport report;
};

/// Coverage path of a triangle mesh (cleaned, oriented, cut into disk charts, flattened; any
/// genus: handles are cut along their loops, or the part decomposed). Throws sweep::Error:
/// kInvalidArgument for invalid options, an empty/invalid mesh, a width larger than the
/// surface (its bounding-box diagonal), or a largest piece with non-manifold edges.
CoveragePath PlanCoverage(const geometry::TriangleMesh& mesh, const std::string& name, const CoverageOptions& options,
                          CoverageDiagnostics* diagnostics = nullptr);
/// Coverage path of a planar polygon with holes (validated: see geometry::ValidatePolygon3).
CoveragePath PlanCoverage(const geometry::Polygon3& polygon, const std::string& name, const CoverageOptions& options,
                          CoverageDiagnostics* diagnostics = nullptr);
/// Coverage path of `mesh`, a model built from `points`, judged on the points
/// (docs/formats.md#path): `coverage` and `max_gap` are over the input points (area-weighted), and
/// `model_fraction` says how much of them the planner's mesh (cleaned, largest component)
/// represents. Throws sweep::Error like PlanCoverage, and for fewer than 3 points.
CoveragePath PlanCoverageOfPoints(const geometry::TriangleMesh& mesh, const geometry::PointCloud& points,
                                  const std::string& name, const CoverageOptions& options,
                                  CoverageDiagnostics* diagnostics = nullptr);
/// Coverage path of a selected point cloud (meshed first: surface::MeshPointCloud), judged on
/// the points (PlanCoverageOfPoints).
CoveragePath PlanCoverageFromCloud(const geometry::PointCloud& cloud, const std::string& name,
                                   const CoverageOptions& options, CoverageDiagnostics* diagnostics = nullptr);
/// Dispatch on the file: .obj/.stl/.ply with faces -> mesh, .pcd/.ply without faces -> cloud,
/// .json -> polygon. The surface name is the file's stem.
CoveragePath PlanCoverageFile(const std::string& path, const CoverageOptions& options,
                              CoverageDiagnostics* diagnostics = nullptr);

/// Path variants for mission planning's `total` objective (docs/formats.md#mission): the
/// few best (sweep direction x start corner) of the surface, shortest first, each with its
/// two end points on the surface and its 3D length; each may also be flown reversed at the
/// same length. Same surface model and sweep as PlanCoverage, without the coverage measure.
/// Throws sweep::Error like PlanCoverage.
std::vector<PathVariant> CoverageVariants(const geometry::TriangleMesh& mesh, const CoverageOptions& options);
std::vector<PathVariant> CoverageVariants(const geometry::Polygon3& polygon, const CoverageOptions& options);

/// sweep.path.v1 exactly per docs/formats.md#path, plus "coverage_paper", "variants",
/// "overlap" and the other extra fields.
Json ToJson(const CoveragePath& path);
/// Parses sweep.path.v1 (extra fields optional); throws sweep::Error naming the field.
CoveragePath CoveragePathFromJson(const Json& j);

}  // namespace sweep::planner
