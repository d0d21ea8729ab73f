#pragma once
// The mission sequencing model: N sites, each with one or more variants, and the costs between
// them. Solver-neutral and free of geometry: the planner layer turns surfaces into this.
//
// A variant is one way of doing a site: it has an entry and an exit (abstracted away here), a
// cost from the start to its entry, an in-site cost, and a transit cost from its exit to the
// entry of every variant of every other site. A plan visits every site exactly once, in some
// order, with one chosen variant each; its cost is
//   start_cost(v_0) + in_cost(v_0) + sum_k [transit(v_{k-1}, v_k) + in_cost(v_k)]
// (an open path: no return). The paper's `transit` objective (eq. 1) is the special case of one
// variant per site with zero in-site cost and transit = the weighted set distance between sites;
// the `total` objective is a generalised TSP (one cluster per site, one node per variant).

#include <string>
#include <vector>

namespace sweep::mission {

/// One way of doing a site. Costs are non-negative and finite (units: whatever the caller uses,
/// typically metres of weighted distance).
struct Variant {
  int site = 0;             ///< index of the site this variant belongs to, 0..num_sites-1
  int reverse = -1;         ///< the variant of the same site with entry and exit swapped (may
                            ///< be itself); -1 = the builder adds none (then local search does
                            ///< not reverse segments through this site)
  double start_cost = 0;    ///< cost from the start to this variant's entry
  double in_cost = 0;       ///< cost inside the site (e.g. coverage path length)
};

/// The data a model is built from. `transit` is V x V row-major (V = variants.size()):
/// transit[a * V + b] = cost from the exit of a to the entry of b; entries between variants of
/// the same site are ignored.
struct ModelData {
  int num_sites = 0;
  std::vector<Variant> variants;
  std::vector<double> transit;
};

/// A plan: the chosen variant of each site, in visiting order.
using Plan = std::vector<int>;

/// An immutable, validated sequencing model (docs/design.md#solvers: model built once, solvers
/// read it).
class MissionModel {
 public:
  /// Validates and builds; throws sweep::Error naming the bad entry (negative or non-finite
  /// cost, site index out of range, a site without variants, wrong matrix size, bad reverse).
  static MissionModel Create(ModelData data);
  /// Convenience for the transit objective: one variant per site, zero in-site cost.
  /// `start_costs` has N entries, `distance` is N x N row-major.
  static MissionModel Transit(std::vector<double> start_costs, std::vector<double> distance);

  int num_sites() const { return num_sites_; }
  int num_variants() const { return static_cast<int>(variants_.size()); }
  const Variant& variant(int v) const { return variants_[v]; }
  const std::vector<int>& site_variants(int s) const { return site_variants_[s]; }
  /// Largest number of variants of any site.
  int max_variants() const { return max_variants_; }
  double transit(int a, int b) const { return transit_[static_cast<std::size_t>(a) * variants_.size() + b]; }
  /// Cost of arriving at variant b from variant a, including b's in-site cost.
  double arc(int a, int b) const { return transit(a, b) + variants_[b].in_cost; }
  /// Cost of starting the plan with variant v (start transit + in-site cost).
  double first(int v) const { return variants_[v].start_cost + variants_[v].in_cost; }

  /// Site-level relaxation used by bounds: min over variant pairs of transit between sites s, t
  /// (N x N), the cheapest start cost of each site, and the cheapest in-site cost of each site.
  /// For one variant per site these are exact.
  double site_transit_lb(int s, int t) const { return site_lb_[static_cast<std::size_t>(s) * num_sites_ + t]; }
  double site_start_lb(int s) const { return site_start_lb_[s]; }
  double site_in_lb(int s) const { return site_in_lb_[s]; }
  /// True when the site-level relaxation is symmetric (site_transit_lb(s,t) == (t,s)).
  bool site_lb_symmetric() const { return site_lb_symmetric_; }

  /// Cost of a plan (does not check it; see CheckPlan).
  double PlanCost(const Plan& plan) const;
  /// Returns "" when `plan` visits every site exactly once with valid variant indices, or a
  /// message naming the first problem (duplicate site, missing site, bad index, wrong length).
  std::string CheckPlan(const Plan& plan) const;

 private:
  MissionModel() = default;
  int num_sites_ = 0;
  int max_variants_ = 0;
  std::vector<Variant> variants_;
  std::vector<double> transit_;
  std::vector<std::vector<int>> site_variants_;
  std::vector<double> site_lb_, site_start_lb_, site_in_lb_;
  bool site_lb_symmetric_ = true;
};

}  // namespace sweep::mission
