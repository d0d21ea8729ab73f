#include "sweep/motion/banded.h"

#include <algorithm>
#include <cmath>

namespace sweep::motion {

void BandedSpd::Resize(int size, int bandwidth) {
  n_ = size;
  b_ = bandwidth;
  a_.assign(static_cast<std::size_t>(n_) * (b_ + 1), 0.0);
}

void BandedSpd::SetZero() { std::fill(a_.begin(), a_.end(), 0.0); }

Eigen::VectorXd BandedSpd::Multiply(const Eigen::VectorXd& x) const {
  Eigen::VectorXd y = Eigen::VectorXd::Zero(n_);
  for (int i = 0; i < n_; ++i)
    for (int j = std::max(0, i - b_); j <= i; ++j) {
      const double v = at(i, j);
      y[i] += v * x[j];
      if (j != i) y[j] += v * x[i];
    }
  return y;
}

bool BandedSpd::Factor() {
  // Row-oriented banded Cholesky: L(i,j) = (A(i,j) - sum_k L(i,k) L(j,k)) / L(j,j); the sums
  // run over contiguous stretches of rows i and j.
  for (int i = 0; i < n_; ++i) {
    double* Li = &a_[static_cast<std::size_t>(i) * (b_ + 1)];  // Li[c] = L(i, i - b + c)
    const int j0 = std::max(0, i - b_);
    for (int j = j0; j <= i; ++j) {
      const double* Lj = &a_[static_cast<std::size_t>(j) * (b_ + 1)];
      const int k0 = std::max(j0, j - b_);
      double s = Li[j - i + b_];
      for (int k = k0; k < j; ++k) s -= Li[k - i + b_] * Lj[k - j + b_];
      if (j < i) {
        Li[j - i + b_] = s / Lj[b_];
      } else {
        if (!(s > 0) || !std::isfinite(s)) return false;
        Li[b_] = std::sqrt(s);
      }
    }
  }
  return true;
}

void BandedSpd::Solve(Eigen::VectorXd& x) const {
  for (int i = 0; i < n_; ++i) {  // L y = b
    double s = x[i];
    for (int k = std::max(0, i - b_); k < i; ++k) s -= at(i, k) * x[k];
    x[i] = s / at(i, i);
  }
  for (int i = n_ - 1; i >= 0; --i) {  // L^T x = y
    double s = x[i];
    for (int k = i + 1; k <= std::min(n_ - 1, i + b_); ++k) s -= at(k, i) * x[k];
    x[i] = s / at(i, i);
  }
}

}  // namespace sweep::motion
