#pragma once
// The one-waypoint IK of ik.h solved by Ipopt (interior point, MUMPS), as the reference the
// damped least-squares solver is measured against (bench/motion_bench.cc) and for small
// problems with hard constraints. Ipopt stays private to this module (docs/design.md#layers).

#include "sweep/motion/ik.h"

namespace sweep::motion {

struct IpoptIkConfig {
  double tolerance = 1e-10;     ///< Ipopt's "tol" on the scaled NLP error
  int max_iterations = 300;
  double max_cpu_s = 1.0;       ///< Ipopt's max_cpu_time
  /// Exact Hessian of the Gauss-Newton model (J^T J) when true, else Ipopt's L-BFGS.
  bool gauss_newton_hessian = true;
  int print_level = 0;          ///< Ipopt's print_level (0 silent, 5 per iteration)
};

/// min |r(q)|^2 (the weighted residual of IkSolver: position and the 3-vector axis error)
/// subject to the joint position limits, over the joints in `active`; q (size n) is the start
/// and receives the solution. The result's errors are evaluated like IkSolver::Evaluate.
/// `ipopt_status` (optional) receives Ipopt's ApplicationReturnStatus.
IkResult SolveIkIpopt(const robot::RobotModel& model, const IkConfig& ik_config,
                      const ToolTarget& target, double* q, JointMask active,
                      const IpoptIkConfig& config = {}, int* ipopt_status = nullptr);

}  // namespace sweep::motion
