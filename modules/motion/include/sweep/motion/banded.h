#pragma once
// A symmetric positive definite banded matrix and its Cholesky factorisation (L L^T), for the
// block-banded normal equations of trajectory optimisation: O(N b^2) time, O(N b) memory.

#include <Eigen/Core>
#include <vector>

namespace sweep::motion {

class BandedSpd {
 public:
  BandedSpd() = default;
  /// N x N with entries only where |i - j| <= bandwidth; all zero.
  BandedSpd(int size, int bandwidth) { Resize(size, bandwidth); }
  void Resize(int size, int bandwidth);
  void SetZero();
  int size() const { return n_; }
  int bandwidth() const { return b_; }
  /// Lower-triangle entry (i >= j, i - j <= bandwidth).
  double& at(int i, int j) { return a_[static_cast<std::size_t>(i) * (b_ + 1) + (j - i + b_)]; }
  double at(int i, int j) const { return a_[static_cast<std::size_t>(i) * (b_ + 1) + (j - i + b_)]; }
  /// Adds v at (i, j) and (j, i); |i - j| <= bandwidth.
  void Add(int i, int j, double v) {
    if (i >= j) at(i, j) += v; else at(j, i) += v;
  }
  /// y = A x.
  Eigen::VectorXd Multiply(const Eigen::VectorXd& x) const;
  /// In-place Cholesky; false when the matrix is not positive definite.
  bool Factor();
  /// Solves A x = b with the factor (after Factor()).
  void Solve(Eigen::VectorXd& b) const;

 private:
  int n_ = 0, b_ = 0;
  std::vector<double> a_;  ///< row i holds columns i-b .. i
};

}  // namespace sweep::motion
