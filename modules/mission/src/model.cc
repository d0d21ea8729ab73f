#include "sweep/mission/model.h"

#include <cmath>
#include <limits>

#include "sweep/core/check.h"

namespace sweep::mission {

MissionModel MissionModel::Create(ModelData d) {
  SWEEP_THROW_UNLESS(d.num_sites >= 1, "mission model: num_sites must be >= 1, got {}", d.num_sites);
  const std::size_t V = d.variants.size();
  SWEEP_THROW_UNLESS(d.transit.size() == V * V, "mission model: transit has {} entries, expected {} x {}",
                     d.transit.size(), V, V);
  MissionModel m;
  m.num_sites_ = d.num_sites;
  m.site_variants_.assign(d.num_sites, {});
  for (std::size_t v = 0; v < V; ++v) {
    const Variant& x = d.variants[v];
    SWEEP_THROW_UNLESS(x.site >= 0 && x.site < d.num_sites, "mission model: variants[{}].site = {} out of range",
                       v, x.site);
    SWEEP_THROW_UNLESS(std::isfinite(x.start_cost) && x.start_cost >= 0,
                       "mission model: variants[{}].start_cost must be finite and >= 0, got {}", v, x.start_cost);
    SWEEP_THROW_UNLESS(std::isfinite(x.in_cost) && x.in_cost >= 0,
                       "mission model: variants[{}].in_cost must be finite and >= 0, got {}", v, x.in_cost);
    if (x.reverse >= 0) {
      SWEEP_THROW_UNLESS(static_cast<std::size_t>(x.reverse) < V && d.variants[x.reverse].site == x.site,
                         "mission model: variants[{}].reverse = {} is not a variant of the same site", v, x.reverse);
    }
    m.site_variants_[x.site].push_back(static_cast<int>(v));
  }
  for (int s = 0; s < d.num_sites; ++s) {
    SWEEP_THROW_UNLESS(!m.site_variants_[s].empty(), "mission model: site {} has no variant", s);
    m.max_variants_ = std::max<int>(m.max_variants_, static_cast<int>(m.site_variants_[s].size()));
  }
  for (std::size_t a = 0; a < V; ++a) {
    for (std::size_t b = 0; b < V; ++b) {
      if (d.variants[a].site == d.variants[b].site) continue;
      const double c = d.transit[a * V + b];
      SWEEP_THROW_UNLESS(std::isfinite(c) && c >= 0, "mission model: transit[{}][{}] must be finite and >= 0, got {}",
                         a, b, c);
    }
  }
  const int N = d.num_sites;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  m.site_lb_.assign(static_cast<std::size_t>(N) * N, kInf);
  m.site_start_lb_.assign(N, kInf);
  m.site_in_lb_.assign(N, kInf);
  for (std::size_t a = 0; a < V; ++a) {
    const int s = d.variants[a].site;
    m.site_start_lb_[s] = std::min(m.site_start_lb_[s], d.variants[a].start_cost);
    m.site_in_lb_[s] = std::min(m.site_in_lb_[s], d.variants[a].in_cost);
    for (std::size_t b = 0; b < V; ++b) {
      const int t = d.variants[b].site;
      if (s == t) continue;
      double& e = m.site_lb_[static_cast<std::size_t>(s) * N + t];
      e = std::min(e, d.transit[a * V + b]);
    }
  }
  for (int s = 0; s < N; ++s) m.site_lb_[static_cast<std::size_t>(s) * N + s] = 0;
  for (int s = 0; s < N && m.site_lb_symmetric_; ++s)
    for (int t = s + 1; t < N; ++t)
      if (std::abs(m.site_lb_[s * N + t] - m.site_lb_[t * N + s]) > 1e-12 * (1 + m.site_lb_[s * N + t])) {
        m.site_lb_symmetric_ = false;
        break;
      }
  m.variants_ = std::move(d.variants);
  m.transit_ = std::move(d.transit);
  return m;
}

MissionModel MissionModel::Transit(std::vector<double> start_costs, std::vector<double> distance) {
  ModelData d;
  d.num_sites = static_cast<int>(start_costs.size());
  for (int s = 0; s < d.num_sites; ++s) d.variants.push_back({s, s, start_costs[s], 0.0});
  d.transit = std::move(distance);
  return Create(std::move(d));
}

double MissionModel::PlanCost(const Plan& plan) const {
  if (plan.empty()) return 0;
  double c = first(plan[0]);
  for (std::size_t k = 1; k < plan.size(); ++k) c += arc(plan[k - 1], plan[k]);
  return c;
}

std::string MissionModel::CheckPlan(const Plan& plan) const {
  if (static_cast<int>(plan.size()) != num_sites_)
    return fmt::format("plan visits {} sites, the model has {}", plan.size(), num_sites_);
  std::vector<int> seen(num_sites_, -1);
  for (std::size_t k = 0; k < plan.size(); ++k) {
    const int v = plan[k];
    if (v < 0 || v >= num_variants()) return fmt::format("plan step {}: variant {} out of range", k, v);
    const int s = variants_[v].site;
    if (seen[s] >= 0) return fmt::format("plan visits site {} twice (steps {} and {})", s, seen[s], k);
    seen[s] = static_cast<int>(k);
  }
  if (!std::isfinite(PlanCost(plan))) return "plan cost is not finite";
  return "";
}

}  // namespace sweep::mission
