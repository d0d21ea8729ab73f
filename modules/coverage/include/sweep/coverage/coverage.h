#pragma once
// Boustrophedon coverage of a flattened surface with holes and the project's coverage
// measure (docs/design.md#pipeline stage 6). Input is a geometry::SurfaceMap (from the surface
// module); output is in the world frame of the map's mesh.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "sweep/geometry/surface_map.h"
#include "sweep/geometry/types.h"

namespace sweep::coverage {

using geometry::Vec2;
using geometry::Vec3;

/// Sweep settings.
struct SweepOptions {
  double width_m = 0.05;          ///< sensor footprint width w: a point is covered within w/2 of the path
  double overlap = 0.0;           ///< fraction of w by which neighbouring lanes overlap, [0, 1)
  double spacing_safety = 0.0;    ///< lanes are at most (1 - safety) x w (1 - overlap) apart on the 3D surface
  double max_step_fraction = 0.45;  ///< waypoints at most this x w apart in 3D (contract: <= 0.5)
  int max_directions = 6;         ///< sweep directions tried (longest polygon edge directions + principal axes)
  int max_variants = 4;           ///< path variants kept (direction x start corner)
  /// true: lane spacing in the plane corrected by the map's measured distortion so lanes stay
  /// w (1 - overlap) apart on the 3D surface; false: the paper's spacing (w in the plane).
  bool correct_distortion = true;
  /// PlanGeodesicSweep also tries rings: level lines round each end of a slit (a boundary
  /// vertex with faces all round it, as a closed surface cut open along one seam has two).
  bool rings = false;
  std::vector<std::string> Validate() const;
};

/// One waypoint: a point on the surface and its unit normal out of the material.
struct PathPoint {
  Vec3 p = Vec3::Zero();
  Vec3 n = Vec3::UnitZ();
  Vec2 uv = Vec2::Zero();  ///< the point in the flattened plane
  int lane = -1;           ///< lane index into SweepPlan::lanes3d, -1 on transitions
  bool lift = false;       ///< the tool leaves the surface between the point before and this one
};

/// A complete path variant: sweep direction x start corner (the cells' order re-optimised).
struct SweepVariant {
  std::string name;            ///< "dir<deg>deg-<corner>[-round-holes]", corner bl|br|tl|tr in the sweep frame (or a geodesic source's name)
  double direction_rad = 0;    ///< lane direction in the flattened plane
  double length_m = 0;         ///< 3D length of the waypoint polyline
  std::vector<PathPoint> points;
};

/// The planned sweep: variants best (shortest) first; variants[0] is the path.
struct SweepPlan {
  std::vector<SweepVariant> variants;
  std::vector<std::vector<Vec3>> lanes3d;            ///< lanes of variants[0], 3D, in path order
  std::vector<std::vector<Vec2>> lanes2d;            ///< the same in the plane
  std::vector<std::pair<int, int>> adjacent_lanes;   ///< neighbouring lanes of one cell (paper measure)
  int cells = 0;                                     ///< boustrophedon cells of variants[0]'s direction
  double lane_spacing_3d_m = 0;                      ///< target lane spacing on the surface
  int lanes = 0;
};

/// Plans a boustrophedon path over the map's boundary polygon (with holes):
/// - per candidate direction, lanes are placed so that their spacing ON THE 3D SURFACE is at
///   most w (1 - overlap): the cross-lane distance per unit of the plane, 1/|grad_S y| per
///   triangle (SurfaceMap::CrossStretch), is maximised over bands of the plane and integrated;
///   lanes sit at equal steps of that conservative 3D distance;
/// - cells of the boustrophedon decomposition (Choset, "Coverage of known spaces: the
///   boustrophedon cellular decomposition", Autonomous Robots 2000), found at lane resolution
///   from the connectivity of the lanes' intervals;
/// - per cell 4 variants (lane order up/down x first lane direction), cells ordered as a small
///   GTSP (Baehnemann et al., "Revisiting boustrophedon coverage path planning as a generalized
///   traveling salesman problem", FSR 2021) by exact dynamic programming over subsets for up to
///   12 cells (greedy above), with straight-line distances between cell ends;
/// - lane ends extended to the boundary within the lane's band and clamped onto the polygon,
///   connections and cell transitions routed inside the polygon (visibility graph shortest path);
/// - mapped back to 3D with the map's back-reference and resampled so that consecutive
///   waypoints are at most max_step_fraction x w apart in 3D.
/// Throws sweep::Error (kInvalidArgument) for invalid options or an empty boundary.
SweepPlan PlanSweep(const geometry::SurfaceMap& map, const SweepOptions& options);

/// Plans lanes along geodesic offsets instead of straight lines in the plane: the lanes are
/// level lines of the geodesic distance on the 3D surface (fast marching on the map's mesh,
/// Kimmel and Sethian, PNAS 1998) from one of the chart's longest boundary sides (split at
/// corners turning more than 35 degrees), from its whole boundary, or (options.rings) from each
/// end of a slit, spaced w (1 - overlap) on
/// the surface itself, so that no distortion correction crowds them; by the coarea formula their
/// total length is about area / spacing. Pieces are joined nearest end first, routed inside the
/// boundary as in PlanSweep. Each source's path is measured on the chart (MeasureCoverage, ~3 mm
/// samples); those covering less than `min_coverage` are dropped, the rest are the variants,
/// shortest first; cells is 1. Throws sweep::Error (kInvalidArgument) for invalid options, an
/// empty map, or when no source's path covers min_coverage (the message gives each figure).
SweepPlan PlanGeodesicSweep(const geometry::SurfaceMap& map, const SweepOptions& options, double min_coverage);
/// PlanGeodesicSweep for a caller that keeps it only when shorter than `max_length_m` (the
/// straight-lane plan's length): when every source's lanes are already at least that long
/// before their gaps are filled (which only lengthens them), std::nullopt, without measuring
/// anything or asking `min_coverage` (called at most once, only when a source may be kept).
/// Otherwise exactly PlanGeodesicSweep(map, options, min_coverage()).
std::optional<SweepPlan> PlanGeodesicSweepIfShorter(const geometry::SurfaceMap& map, const SweepOptions& options,
                                                    double max_length_m, const std::function<double()>& min_coverage);

/// Coverage measure settings.
struct MeasureOptions {
  double width_m = 0.05;
  double samples_per_m2 = 1e6;   ///< area-uniform sample density (1e6: ~1 mm spacing)
  int min_samples = 20000;
  int max_samples = 2000000;
  std::uint64_t seed = 1;
  int keep_uncovered = 5000;     ///< uncovered samples returned (for pictures)
  /// Path indices i (increasing, 1 <= i < path size) where the tool is lifted off the surface
  /// from point i - 1 to point i (a surface of several pieces): that step leaves no footprint.
  std::vector<std::size_t> lifts;
  std::vector<std::string> Validate() const;
};

/// The settings with which a chart's candidate paths are compared (~3 mm samples, 4000 to
/// 200000 of them, no uncovered samples kept): coarser than the final measure, fine enough to
/// tell 0.05 percentage points apart.
MeasureOptions ChartCheckOptions(double width_m);
/// The positions of a path's points: the polyline MeasureCoverage takes.
std::vector<Vec3> Positions(const std::vector<PathPoint>& points);
/// The length of the polyline through a path's points (m).
double PathLength(const std::vector<PathPoint>& points);
/// A candidate's coverage of its chart, as candidates are compared: MeasureCoverage on the
/// chart's mesh with ChartCheckOptions(width_m).
double ChartCoverage(const geometry::SurfaceMap& map, const SweepVariant& v, double width_m);

/// The project's coverage measure on the TRUE 3D surface.
struct CoverageReport {
  double coverage = 0;          ///< fraction of samples within w/2 of the path polyline
  double max_gap_m = 0;         ///< largest distance of any sample to the path
  Vec3 worst_point = Vec3::Zero();
  double area_m2 = 0;
  double length_m = 0;          ///< path polyline length
  double length_ratio = 0;      ///< length / (area / w)
  double mean_passes = 0;       ///< mean number of distinct passes over covered samples
  double multi_pass_fraction = 0;  ///< fraction of covered samples seen by >= 2 passes
  int samples = 0;
  std::vector<Vec3> uncovered;  ///< up to keep_uncovered uncovered samples
};

/// Area-uniform random samples on `surface` (fixed seed), covered when within w/2 of the
/// polyline `path` (a uniform grid of path segments makes each query local). Throws
/// sweep::Error for an empty surface/path or invalid options.
CoverageReport MeasureCoverage(const geometry::TriangleMesh& surface, const std::vector<Vec3>& path,
                               const MeasureOptions& options);

/// The measure on a set of input points (a selected point cloud, docs/formats.md#path): the
/// surface is the points, each standing for the area around it.
struct PointCoverageReport {
  double coverage = 0;       ///< area-weighted fraction of the points within w/2 of the path
  double max_gap_m = 0;      ///< largest distance of any point to the path
  Vec3 worst_point = Vec3::Zero();
  double area_m2 = 0;        ///< sum of the points' area weights
  double spacing_m = 0;      ///< median nearest-neighbour spacing of the points
  int points = 0;
  int uncovered_points = 0;
  std::vector<Vec3> uncovered;  ///< up to keep_uncovered uncovered points
};

/// Area each point stands for: pi R^2 / (points within R of it, itself included), with R twice
/// the median nearest-neighbour spacing (a uniform grid makes it local; the spacing is
/// estimated on up to 2000 points). Points at the selection's border (within R of it) are
/// weighted up to twice, a band of width R. Throws sweep::Error for fewer than 3 points or
/// non-finite coordinates.
std::vector<double> PointAreaWeights(const std::vector<Vec3>& points, double* spacing_m = nullptr);

/// Coverage of `points` by the polyline `path`: a point is covered within w/2 (+ 1 nm) of it. Throws
/// sweep::Error for an empty path, fewer than 3 points or invalid options (only width_m and
/// keep_uncovered of `options` are used).
PointCoverageReport MeasurePointCoverage(const std::vector<Vec3>& points, const std::vector<Vec3>& path,
                                         const MeasureOptions& options);

/// The paper's measure (sec. III-A): between each pair of adjacent contours a triangle strip
/// is built; per triangle the sensor covers a trapezium of height min(w/2, h) at the base and
/// a triangle of height min(w/2, h - that) at the apex. Returns covered / strip area (1 if no pairs).
double PaperCoverage(const std::vector<std::vector<Vec3>>& lanes, const std::vector<std::pair<int, int>>& adjacent,
                     double width_m);

}  // namespace sweep::coverage
