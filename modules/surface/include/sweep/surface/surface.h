#pragma once
// The surface model (docs/design.md#pipeline stage 5): a selected surface (mesh or point cloud)
// cleaned, oriented out of the material, cut into a topological disk where needed and
// flattened to the plane with its back-reference (geometry::SurfaceMap).

#include <optional>
#include <string>
#include <vector>

#include "sweep/geometry/surface_map.h"
#include "sweep/geometry/types.h"

namespace sweep::surface {

using geometry::PointCloud;
using geometry::SurfaceMap;
using geometry::TriangleMesh;
using geometry::Vec2;
using geometry::Vec3;

/// Mesh clean-up settings.
struct CleanOptions {
  double merge_tolerance_m = -1;             ///< vertices closer than this are merged; <= 0: 1e-6 x bbox diagonal
  double min_component_area_fraction = 0.05;  ///< components smaller than this x the largest are dropped
  bool keep_largest_only = false;            ///< keep only the largest component
  double min_altitude_fraction = 1e-7;       ///< faces lower than this x bbox diagonal are slivers and dropped
  /// Every problem at once, empty when valid.
  std::vector<std::string> Validate() const;
};

struct CleanReport {
  int merged_vertices = 0;
  int degenerate_faces = 0;   ///< repeated index or sliver (altitude below the threshold)
  int duplicate_faces = 0;
  int dropped_components = 0;
  int kept_components = 0;
  int unused_vertices = 0;
};

/// Merges duplicate vertices, drops degenerate, sliver and duplicate faces and small
/// components, and removes unused vertices. Throws sweep::Error if the input is invalid or
/// nothing remains.
TriangleMesh CleanMesh(const TriangleMesh& mesh, const CleanOptions& options, CleanReport* report = nullptr);

/// How to choose the outside of a surface.
struct OrientOptions {
  std::optional<Vec3> viewpoint;  ///< normals point towards this point (e.g. the scanning camera), world frame
  std::optional<Vec3> hint;       ///< else: normals have a positive component along this direction
};

/// Makes face orientation consistent across manifold edges (breadth-first flips) and then
/// chooses the outside: `viewpoint`, else `hint`, else for closed surfaces positive volume,
/// else for tubes (two or more boundary loops with ~zero geodesic turning) away from the axis
/// through the end loops' centres, else the area-weighted majority of the input orientation.
/// Recomputes vertex normals. Returns the rule used.
std::string OrientMesh(TriangleMesh& mesh, const OrientOptions& options);

/// Topology of a (connected) mesh.
struct Topology {
  int vertices = 0, edges = 0, faces = 0;
  int components = 0;
  int boundary_loops = 0;
  int non_manifold_edges = 0;
  int euler = 0;  ///< V - E + F
  int genus = 0;  ///< (2 - euler - loops) / 2 for one component
  std::vector<double> loop_turning_rad;  ///< discrete geodesic turning of each loop (2 pi outer, -2 pi hole, ~0 tube end)
  std::vector<double> loop_length_m;
  std::string kind;  ///< "disk" (one loop, maybe holes), "tube" (>= 2 loops of ~zero turning), "closed", "other"
};
Topology AnalyseTopology(const TriangleMesh& mesh);

/// A mesh cut into a topological disk (with holes) and the seams it was cut along.
struct CutResult {
  TriangleMesh mesh;
  std::vector<int> original_vertex;        ///< per vertex of `mesh`, its vertex in the input
  std::vector<std::vector<int>> seams;     ///< vertex paths (input indices) cut along
};

/// Cuts closed and tubular surfaces into a disk: a tube (pipe, open tank) along the shortest
/// edge path between its end loops (a generator line on a cylinder); a closed genus-0
/// surface along the shortest path between two far-apart vertices; a surface of genus g > 0
/// first along 2g short loops through one vertex that cut its handles (a torus along a
/// meridian and a longitude; holes stay holes), then as the genus-0 surface that is left.
/// Disks are returned as they are. Throws sweep::Error for non-manifold meshes, several
/// components, or a handle cut that fails.
CutResult CutToDisk(const TriangleMesh& mesh);

/// Point-cloud meshing settings.
struct MeshingOptions {
  double max_edge_factor = 3.0;       ///< drop triangles with an edge longer than this x the median point spacing
  double planar_rms_fraction = 0.01;  ///< planar if the RMS distance to the plane is below this x the extent
  double cylinder_rms_fraction = 0.05;  ///< cylindrical if the RMS radial residual is below this x the radius
  std::vector<std::string> Validate() const;
};

/// Meshes the points of one selected segment. A 2D parameterisation of the points is fitted:
/// a plane (PCA) for planar segments, a cylinder (axis from the normals, circle by the
/// algebraic Kasa fit) for pipes, cut at the largest angular gap; otherwise the best plane as a
/// height field. The parameter points are Delaunay-triangulated and triangles with edges longer
/// than `max_edge_factor` x the median nearest-neighbour spacing (in 2D or 3D) are culled.
/// A height field whose culled mesh keeps less than 90 % of the points in its largest piece (an
/// object seen from several sides) is reconstructed in 3D by CGAL's advancing front instead
/// when that keeps more; with normals, first as the zero level set of the points' signed
/// distance (MeshOrientedPoints, grid step 2 spacings, trimmed at 1.6 steps unless trimming
/// loses more than 1 % of the points from its largest piece), kept when that largest piece
/// passes within 2 spacings of more points than the height field's holds as vertices and
/// of at least as many points as the advancing front's holds, less 5 %. `model` (optional) gets
/// "plane", "cylinder", "height-field", "implicit" or "advancing-front". Throws sweep::Error
/// (kInvalidArgument) for fewer than 3 points or a cloud too sparse to mesh.
TriangleMesh MeshPointCloud(const PointCloud& cloud, const MeshingOptions& options, std::string* model = nullptr);

/// Meshes an oriented point set (one normal per point, pointing out of the material, as a
/// scan's normals point towards its cameras) as the zero level set of its signed distance
/// estimate on a grid of step `h` (m): a single sheet through noisy, doubled layers, open where
/// the points end (nodes farther than 2.5 h from every point are left out, and with `trim` > 0
/// faces farther than trim x h from every point are cut off; cutting can split the sheet where
/// only such faces joined its pieces), manifold (no edge
/// with three faces, no vertex joining two sheets), faces oriented along the normals; edges
/// shorter than 0.3 h collapsed and the vertices smoothed on the level set (even faces whose
/// normals do not scatter). Vertices are not the input points; points that are not finite or
/// have no normal take no part. Throws sweep::Error (kInvalidArgument) without normals, for
/// h <= 0, trim outside [0, 3], or points spanning 2^20 grid steps or more.
TriangleMesh MeshOrientedPoints(const PointCloud& cloud, double h, double trim = 0);
/// The same for several trims (one mesh per value, in order), the distance estimate and the
/// level set computed once.
std::vector<TriangleMesh> MeshOrientedPoints(const PointCloud& cloud, double h, const std::vector<double>& trims);

/// Flattening settings.
struct FlattenOptions {
  /// "default": exact hinge unfolding when the disk is developable (|angle defect| below the
  /// tolerance at every interior vertex), else CGAL's LSCM, rescaled to preserve total area.
  /// "paper": the paper's method (sec. II-B2, its ref. [30]): each new vertex is projected into
  /// the plane of the already-flattened neighbour face (shortens edges by the cosine of the
  /// dihedral angle). "lscm" / "hinge": force one.
  std::string method = "default";
  double developable_tolerance_rad = 1e-5;
  std::vector<std::string> Validate() const;
};

struct FlattenReport {
  std::string method;             ///< "hinge", "lscm", "paper"
  double max_angle_defect_rad = 0;
  double max_edge_error_rel = 0;  ///< max | |uv edge| / |3D edge| - 1 |
  double sigma_min = 1, sigma_max = 1;  ///< extreme singular values of d p3 / d uv over the faces
  double area_ratio = 1;          ///< 3D area / 2D area
};

/// Flattens a disk-topology mesh. Throws sweep::Error if the mesh is not a disk (use
/// CutToDisk first) or the parameterisation fails (kInternal).
SurfaceMap Flatten(const TriangleMesh& disk, const FlattenOptions& options, FlattenReport* report = nullptr);

/// Splits a mesh into charts (face sets connected across edges whose faces' normals differ by
/// less than `feature_angle_rad`; boundary and non-manifold edges also separate). Each chart is
/// returned with its own compacted vertices and vertex normals recomputed within the chart, so
/// normals are not averaged across sharp edges. Charts are sorted by decreasing area.
std::vector<TriangleMesh> SplitAtFeatureEdges(const TriangleMesh& mesh, double feature_angle_rad);

/// The whole surface model step.
struct SurfaceOptions {
  CleanOptions clean;
  OrientOptions orient;
  FlattenOptions flatten;
  /// Charts: an open surface (disk or tube) is flattened whole when the flattening's stretch
  /// stays within [1 / max_stretch, max_stretch]; otherwise, and always for closed surfaces or
  /// genus > 0 (a solid pipe with walls), the surface is split at edges sharper than
  /// `feature_angle_rad` and every chart is cut and flattened on its own.
  double feature_angle_rad = 0.6981317007977318;  ///< 40 degrees
  double max_stretch = 1.25;
  /// A part that is no disk (handles, tunnels, a failed cut or flattening) is decomposed into
  /// regions whose smoothed normals stay within this cone of the region's mean normal, each
  /// split further until it is a disk (always possible: a triangle is one).
  double cone_rad = 1.0471975511965976;  ///< 60 degrees
  /// Holes (boundary loops other than a piece's longest) whose loop's diameter (the largest
  /// distance between two of its vertices) is at most this are closed for charting, each by a
  /// fan round its centroid (a scan's pinholes, a
  /// bolt hole the tool spans): the charts and lanes run across them. The true surface
  /// (PreparedSurface::surface) keeps them, so coverage is never claimed on a filled hole.
  /// 0: every hole is kept.
  double fill_holes_m = 0;
  std::vector<std::string> Validate() const;
};

/// Closes every hole of `mesh` (oriented, manifold) whose boundary loop has a diameter of at
/// most `max_diameter_m`, except its longest loop, by a fan from a new vertex at the loop's
/// centroid; a fan that would fold (a triangle facing against its boundary face, or a degenerate
/// one) is not made, nor one on a loop that is pinched, open, or whose faces are not all on one
/// side (inconsistently oriented). Returns the number of holes closed.
int FillSmallHoles(TriangleMesh& mesh, double max_diameter_m);

/// One flattened chart of a surface.
struct Chart {
  SurfaceMap map;          ///< of the chart, cut into a disk
  Topology topology;       ///< of the chart before cutting
  FlattenReport flatten;
  int seams = 0;
  int piece = 0;           ///< the connected piece of the surface it lies on (0: the largest)
};

struct PreparedSurface {
  std::vector<Chart> charts;  ///< at least one; grouped by piece, the largest piece's first
  TriangleMesh surface;    ///< the cleaned, oriented (uncut) mesh: the true surface
  Topology topology;       ///< of `surface` (of all its pieces together)
  int pieces = 0;          ///< connected pieces charted (each >= clean.min_component_area_fraction of the largest)
  CleanReport clean;
  std::string orientation_rule;
  bool split = false;      ///< true when the surface was split at feature edges
  int decomposed_parts = 0;  ///< parts that were no disk and were decomposed into disk charts
  bool speckled = false;   ///< the feature-edge split was speckle (scan noise): decomposed whole
  int filled_holes = 0;    ///< holes closed for charting (SurfaceOptions::fill_holes_m)
  double dropped_area = 0;   ///< area of degenerate faces no chart holds (m^2)
  /// A closed genus-0 surface of one piece that was split is also cut whole along its seam and
  /// flattened however stretched: a planner may cover it in rings round the seam's end (a
  /// capsule cap to cap) where that is shorter than the split charts joined.
  std::optional<Chart> whole;
};

/// Clean (keeping every component of at least clean.min_component_area_fraction of the
/// largest's area: a selection of two plates is two pieces), orient each piece, split into
/// charts when needed, cut and flatten; any topology ends in disk charts (handles are cut
/// between charts). Charts are grouped by piece, the largest piece's first. Throws
/// sweep::Error for invalid options, non-manifold or empty meshes.
PreparedSurface PrepareSurface(const TriangleMesh& mesh, const SurfaceOptions& options);

}  // namespace sweep::surface
