#include "sweep/motion/ipopt_ik.h"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>

#include <algorithm>
#include <vector>

#include "sweep/core/check.h"

namespace sweep::motion {

namespace {

class IkNlp : public Ipopt::TNLP {
 public:
  IkNlp(const robot::RobotModel& model, const IkConfig& cfg, const ToolTarget& target, double* q,
        JointMask active, bool gn_hessian)
      : model_(model), ik_(model, cfg), target_(target), q_(q), gn_(gn_hessian) {
    for (int i = 0; i < model.num_joints(); ++i)
      if (active & (1u << i)) idx_.push_back(i);
    full_.assign(q, q + model.num_joints());
  }

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac,
                    Ipopt::Index& nnz_h, IndexStyleEnum& style) override {
    n = static_cast<Ipopt::Index>(idx_.size());
    m = 0;
    nnz_jac = 0;
    nnz_h = n * (n + 1) / 2;
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* xl, Ipopt::Number* xu, Ipopt::Index,
                       Ipopt::Number*, Ipopt::Number*) override {
    for (Ipopt::Index c = 0; c < n; ++c) {
      const auto& j = model_.joint(idx_[static_cast<std::size_t>(c)]);
      xl[c] = j.bounded() ? j.lower : -1e19;
      xu[c] = j.bounded() ? j.upper : 1e19;
    }
    return true;
  }
  bool get_starting_point(Ipopt::Index n, bool, Ipopt::Number* x, bool, Ipopt::Number*,
                          Ipopt::Number*, Ipopt::Index, bool, Ipopt::Number*) override {
    for (Ipopt::Index c = 0; c < n; ++c) x[c] = full_[static_cast<std::size_t>(idx_[static_cast<std::size_t>(c)])];
    return true;
  }
  bool eval_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number& f) override {
    Update(n, x);
    f = r_.squaredNorm();
    return true;
  }
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number* g) override {
    Update(n, x);
    for (Ipopt::Index c = 0; c < n; ++c)
      g[c] = 2.0 * J_.col(idx_[static_cast<std::size_t>(c)]).dot(r_);
    return true;
  }
  bool eval_g(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Number*) override {
    return true;
  }
  bool eval_jac_g(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Index,
                  Ipopt::Index*, Ipopt::Index*, Ipopt::Number*) override {
    return true;
  }
  bool eval_h(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number obj_factor,
              Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Index* irow,
              Ipopt::Index* jcol, Ipopt::Number* values) override {
    Ipopt::Index k = 0;
    if (values == nullptr) {
      for (Ipopt::Index a = 0; a < n; ++a)
        for (Ipopt::Index b = 0; b <= a; ++b) {
          irow[k] = a;
          jcol[k] = b;
          ++k;
        }
      return true;
    }
    Update(n, x);
    for (Ipopt::Index a = 0; a < n; ++a)
      for (Ipopt::Index b = 0; b <= a; ++b)
        // Gauss-Newton plus a tiny diagonal: the wrist roll about the tool axis has a zero
        // column (its rotation is free), which would make the model Hessian singular.
        values[k++] = obj_factor * (2.0 * J_.col(idx_[static_cast<std::size_t>(a)])
                                              .dot(J_.col(idx_[static_cast<std::size_t>(b)])) +
                                    (a == b ? 1e-6 : 0.0));
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Ipopt::Index n, const Ipopt::Number* x,
                         const Ipopt::Number*, const Ipopt::Number*, Ipopt::Index,
                         const Ipopt::Number*, const Ipopt::Number*, Ipopt::Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    for (Ipopt::Index c = 0; c < n; ++c) q_[idx_[static_cast<std::size_t>(c)]] = x[c];
    model_.Clamp(q_);
  }
  IkSolver& ik() { return ik_; }

 private:
  void Update(Ipopt::Index n, const Ipopt::Number* x) {
    for (Ipopt::Index c = 0; c < n; ++c) full_[static_cast<std::size_t>(idx_[static_cast<std::size_t>(c)])] = x[c];
    ik_.ResidualAndJacobian(target_, full_.data(), r_, J_);
  }
  const robot::RobotModel& model_;
  IkSolver ik_;
  ToolTarget target_;
  double* q_;
  bool gn_;
  std::vector<int> idx_;
  std::vector<double> full_;
  Eigen::Matrix<double, 6, 1> r_;
  Eigen::MatrixXd J_;
};

}  // namespace

IkResult SolveIkIpopt(const robot::RobotModel& model, const IkConfig& ik_config,
                      const ToolTarget& target, double* q, JointMask active,
                      const IpoptIkConfig& config, int* ipopt_status) {
  SWEEP_THROW_UNLESS(config.tolerance > 0 && config.max_iterations > 0 && config.max_cpu_s > 0,
                     "bad Ipopt IK config: tolerance {}, max_iterations {}, max_cpu_s {}",
                     config.tolerance, config.max_iterations, config.max_cpu_s);
  Ipopt::SmartPtr<IkNlp> nlp = new IkNlp(model, ik_config, target, q, active,
                                         config.gauss_newton_hessian);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", config.print_level);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetNumericValue("tol", config.tolerance);
  app->Options()->SetIntegerValue("max_iter", config.max_iterations);
  app->Options()->SetNumericValue("max_cpu_time", config.max_cpu_s);
  if (!config.gauss_newton_hessian)
    app->Options()->SetStringValue("hessian_approximation", "limited-memory");
  const Ipopt::ApplicationReturnStatus init = app->Initialize();
  SWEEP_THROW_UNLESS(init == Ipopt::Solve_Succeeded, "Ipopt failed to initialise (status {})",
                     static_cast<int>(init));
  const Ipopt::ApplicationReturnStatus st = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(nlp));
  if (ipopt_status) *ipopt_status = static_cast<int>(st);
  IkResult res = nlp->ik().Evaluate(target, q);
  Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics();
  if (IsValid(stats)) res.iterations = stats->IterationCount();
  return res;
}

}  // namespace sweep::motion
