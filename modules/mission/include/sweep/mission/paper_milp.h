#pragma once
// The seed paper's mission-planning MILP, eq. (1)-(6), kept as the baseline (`paper-milp`):
// Ly, Munks, Merkt, Havoutis, "Asymptotically Optimized Multi-Surface Coverage Path Planning
// for Loco-Manipulation in Inspection and Monitoring", section II-B1.
//
// Variables: x_ij binary (surface j at step i, eq. 2), S_i and G_i in R^3 (eq. 3: the entry
// and exit point at step i), d_i >= 0 (the linearised distance term of eq. 1), r_i >= 0 (its
// horizontal part). Constraints: assignment (4), (5); (6) "S_i, G_i in B_j if x_ij = 1" as
// big-M on the half-spaces of B_j = the convex hull of surface j (its plane as two
// inequalities and the in-plane edges of its 2D hull), M computed per row from the scene's
// bounding box. Objective (1): sum_i d_i with d_i >= || S_i - G_{i-1} || (G_{-1} = start),
// the Euclidean norm under-approximated by a nested polyhedral norm:
//   r_i >= cos(a_k) dx + sin(a_k) dy,  a_k = 2 pi k / A,          k = 0..A-1   (A facets)
//   d_i >= cos(e_l) r_i + sin(e_l) dz,  e_l = -pi/2 + pi l / E,    l = 0..E     (E+1 facets)
// so cos(pi/A) cos(pi/(2E)) ||D|| <= d <= ||D||: with the defaults A = 32, E = 16 the MILP
// objective is within a relative 0.97 % below the true distance (RelativeErrorBound()).
// Inputs are already scaled by sqrt(w) per axis (weighted metric = Euclidean after scaling).
// Solved with CBC's standard driver (CbcMain: presolve, cuts, heuristics) under the time
// limit. The true cost of the returned plan must be recomputed by the caller from the points.

#include <array>
#include <vector>

#include "sweep/core/cancel.h"
#include "sweep/core/expected.h"

namespace sweep::mission {

using Point3 = std::array<double, 3>;

/// A site as a planar convex set: the convex hull of `vertices` (all in one plane within
/// `plane_tolerance`; sites that are not planar are rejected with kInvalidArgument).
struct ConvexSite {
  std::vector<Point3> vertices;
};

struct PaperMilpOptions {
  double time_limit_s = 10.0;
  int azimuth_facets = 32;    ///< A (>= 4)
  int elevation_facets = 16;  ///< E (>= 2)
  double plane_tolerance = 1e-6;
  /// Relative under-estimate the polyhedral norm allows: 1 / (cos(pi/A) cos(pi/(2E))) - 1.
  double RelativeErrorBound() const;
};

struct PaperMilpResult {
  std::vector<int> order;             ///< site index at step i
  std::vector<Point3> entry, exit;    ///< S_i, G_i (scaled coordinates) as CBC returns them
  double milp_objective = 0;          ///< the linearised objective (<= true cost of the points)
  double milp_bound = 0;              ///< CBC's best bound: a valid lower bound of the true optimum
  bool proven = false;                ///< CBC proved the MILP optimal before the limit
  double seconds = 0;
  int rows = 0, cols = 0;
};

/// Solves the paper's MILP. kTimeLimit / kCancelled when stopped without any integer solution,
/// kInvalidArgument for a non-planar site or bad options.
Expected<PaperMilpResult> SolvePaperMilp(const Point3& start, const std::vector<ConvexSite>& sites,
                                         const PaperMilpOptions& options, const StopCondition& stop);

}  // namespace sweep::mission
