// Properties of the streaming loop's pure parts (command.h), on random inputs: the interpolant
// passes through its points without overshoot, continuous in velocity; the limiter never sends
// a step beyond a velocity or acceleration limit and meets a target without passing it; a stop
// brings every joint to rest together, within its limits, never reversing.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "sweep/bridge/command.h"
#include "sweep/core/check.h"

namespace sweep::bridge {
namespace {

double Uniform(std::mt19937& rng, double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); }

JointLimit RandomLimit(std::mt19937& rng) {
  JointLimit l;
  l.name = "j";
  l.lower = Uniform(rng, -3, 0);
  l.upper = l.lower + Uniform(rng, 0.1, 5);
  l.velocity = Uniform(rng, 0.05, 3);
  l.acceleration = Uniform(rng, 0.2, 20);
  return l;
}

TEST(MonotoneCubic, PassesThroughItsPointsWithoutOvershootAndWithContinuousVelocity) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 3;
    const auto K = static_cast<std::size_t>(std::uniform_int_distribution<int>(2, 12)(rng));
    std::vector<double> t(K), q(K * n);
    double time = Uniform(rng, -5, 5);
    for (std::size_t k = 0; k < K; ++k) {
      t[k] = time;
      time += Uniform(rng, 0.001, 2);
      for (int i = 0; i < n; ++i)
        // Some joints hold still for a while, as in a trajectory: flat stretches must stay flat.
        q[k * n + i] = k > 0 && Uniform(rng, 0, 1) < 0.2 ? q[(k - 1) * n + i] : Uniform(rng, -2, 2);
    }
    const MonotoneCubic f(t, q, n);
    ASSERT_EQ(f.points(), K);
    std::size_t hint = 0;
    for (std::size_t s = 0; s + 1 < K; ++s) {
      const double h = t[s + 1] - t[s];
      for (int step = 0; step <= 40; ++step) {
        const double ta = t[s] + h * step / 40.0;
        hint = f.Segment(ta, hint);
        // At a point the segment found may be the next one: both give the point's state.
        ASSERT_TRUE(hint == s || (step == 40 && hint == s + 1)) << trial << " " << s << " " << step;
        for (int i = 0; i < n; ++i) {
          double qs, vs;
          f.Sample(s, ta, i, &qs, &vs);
          const double a = q[s * n + i], b = q[(s + 1) * n + i];
          EXPECT_GE(qs, std::min(a, b) - 1e-12) << "overshoot below, trial " << trial;
          EXPECT_LE(qs, std::max(a, b) + 1e-12) << "overshoot above, trial " << trial;
          // Monotone: the velocity never points against the segment's direction.
          EXPECT_GE(vs * (b - a), -1e-9) << trial;
          if (step == 0) {
            EXPECT_NEAR(qs, a, 1e-12);
          }
          if (step == 40) {
            EXPECT_NEAR(qs, b, 1e-12);
          }
          // The velocity is the position's derivative (central difference inside the segment).
          if (step > 0 && step < 40) {
            const double d = 1e-6 * h;
            double qp, qm, dummy;
            f.Sample(s, ta + d, i, &qp, &dummy);
            f.Sample(s, ta - d, i, &qm, &dummy);
            EXPECT_NEAR((qp - qm) / (2 * d), vs, 1e-5 * (1 + std::abs(vs))) << trial;
          }
        }
      }
    }
    for (int i = 0; i < n; ++i) {
      double qe, ve;
      f.Sample(0, t[0], i, &qe, &ve);
      EXPECT_EQ(ve, 0.0) << "starts at rest";
      f.Sample(K - 2, t[K - 1], i, &qe, &ve);
      EXPECT_NEAR(ve, 0.0, 1e-12) << "ends at rest";
      // Continuous velocity at every inner point: both segments give the point's tangent.
      for (std::size_t k = 1; k + 1 < K; ++k) {
        double q0, v0, q1, v1;
        f.Sample(k - 1, t[k], i, &q0, &v0);
        f.Sample(k, t[k], i, &q1, &v1);
        EXPECT_NEAR(v0, v1, 1e-9 * (1 + std::abs(v0)));
        EXPECT_NEAR(v1, f.tangent(k, i), 1e-9 * (1 + std::abs(v1)));
        EXPECT_NEAR(q0, q1, 1e-12);
      }
    }
    // Outside the points' times: clamped to the first and the last point.
    double qb, vb;
    f.Sample(f.Segment(t[0] - 1), t[0] - 1, 0, &qb, &vb);
    EXPECT_EQ(qb, q[0]);
    f.Sample(f.Segment(time + 1), time + 1, 0, &qb, &vb);
    EXPECT_NEAR(qb, q[(K - 1) * n], 1e-12);
  }
}

TEST(MonotoneCubic, OnePointIsHeldAndBadInputIsRefusedNamingTheProblem) {
  const MonotoneCubic one({2.0}, {0.5, -0.25}, 2);
  double q, v;
  one.Sample(one.Segment(7), 7, 1, &q, &v);
  EXPECT_EQ(q, -0.25);
  EXPECT_EQ(v, 0);
  auto message = [](auto&& make) {
    try {
      make();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([] { MonotoneCubic({0, 1}, {0, 1, 2}, 2); }).find("3 positions for 2 points of 2 joints"),
            std::string::npos);
  EXPECT_NE(message([] { MonotoneCubic({0, 1, 1}, {0, 1, 2}, 1); }).find("times must increase: point 2"),
            std::string::npos);
  EXPECT_NE(message([] { MonotoneCubic({0, 1}, {0, NAN}, 1); }).find("position of joint 0 at point 1 is nan"),
            std::string::npos);
  EXPECT_NE(message([] { MonotoneCubic({}, {}, 1); }).find("at least one point"), std::string::npos);
}

TEST(LimitStep, NeverSendsAStepBeyondTheVelocityOrAccelerationLimitFromAStateWithinThem) {
  std::mt19937 rng(5);
  int clamped = 0, limited = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    const JointLimit l = RandomLimit(rng);
    const double dt = Uniform(rng, 1e-4, 0.02);
    double q = Uniform(rng, l.lower, l.upper), v = Uniform(rng, -l.velocity, l.velocity);
    // A run of random desired states, some far outside the limits or jumping.
    for (int tick = 0; tick < 20; ++tick) {
      const double qd = Uniform(rng, l.lower - 1, l.upper + 1), vd = Uniform(rng, -2 * l.velocity, 2 * l.velocity);
      const JointCommand c = LimitStep(l, q, v, qd, vd, dt);
      ASSERT_TRUE(std::isfinite(c.q));
      ASSERT_GE(c.q, l.lower);
      ASSERT_LE(c.q, l.upper);
      const double step_v = (c.q - q) / dt;
      if (c.position_clamped) {
        ++clamped;  // the position limit wins over the others for that step
      } else {
        ASSERT_LE(std::abs(step_v), l.velocity * (1 + 1e-9) + 1e-12) << "trial " << trial;
        ASSERT_LE(std::abs(step_v - v), l.acceleration * dt * (1 + 1e-6) + 1e-12) << "trial " << trial;
      }
      limited += c.velocity_limited || c.acceleration_limited;
      q = c.q;
      v = step_v;
      if (c.position_clamped) v = 0;  // the robot stopped at its limit
    }
  }
  EXPECT_GT(limited, 1000) << "the desired states must push against the limits, or this proves little";
  std::printf("%d steps limited, %d clamped at a position limit\n", limited, clamped);
}

TEST(LimitStep, MeetsAFixedTargetFromRestWithoutPassingItAndInBoundedTime) {
  std::mt19937 rng(9);
  for (int trial = 0; trial < 2000; ++trial) {
    const JointLimit l = RandomLimit(rng);
    const double dt = Uniform(rng, 1e-3, 0.01);
    const double q0 = Uniform(rng, l.lower, l.upper), qd = Uniform(rng, l.lower, l.upper);
    const double e = std::abs(qd - q0);
    // Rest to rest at the limits takes at most e / vmax + vmax / amax, or 2 sqrt(e / amax)
    // when vmax is not reached; the discrete braking adds a few ticks.
    const double bound_s = (e >= l.velocity * l.velocity / l.acceleration ? e / l.velocity + l.velocity / l.acceleration
                                                                           : 2 * std::sqrt(e / l.acceleration)) +
                           l.velocity / l.acceleration;
    const auto max_ticks = static_cast<int>(std::ceil(bound_s / dt)) + 20;
    double q = q0, v = 0;
    int ticks = 0;
    for (; ticks < max_ticks && !(q == qd && v == 0); ++ticks) {
      const JointCommand c = LimitStep(l, q, v, qd, 0.0, dt);
      ASSERT_FALSE(c.position_clamped) << "a target inside the limits is met inside them";
      // Never past the target, never back towards the start.
      ASSERT_GE((c.q - qd) * (q0 - qd), -1e-12 * (1 + e)) << "passed the target, trial " << trial << " tick " << ticks;
      ASSERT_LE(std::abs(c.q - qd), std::abs(q - qd) + 1e-12) << "moved away, trial " << trial;
      v = (c.q - q) / dt;
      q = c.q;
      if (std::abs(q - qd) < 1e-12 && std::abs(v) < 1e-9) {
        q = qd;
        v = 0;
      }
    }
    EXPECT_LT(ticks, max_ticks) << "trial " << trial << ": not at the target after " << max_ticks << " ticks (" << e
                                << " away, vmax " << l.velocity << ", amax " << l.acceleration << ", dt " << dt
                                << "), " << std::abs(q - qd) << " left";
  }
}

TEST(StopStep, EveryJointComesToRestOnTheSameTickWithinItsLimitAndNeverReverses) {
  std::mt19937 rng(13);
  for (int trial = 0; trial < 2000; ++trial) {
    const int n = 7;
    std::vector<JointLimit> lim;
    std::vector<double> q(n), v(n), decel(n);
    for (int i = 0; i < n; ++i) {
      lim.push_back(RandomLimit(rng));
      q[i] = Uniform(rng, lim[i].lower, lim[i].upper);
      v[i] = Uniform(rng, 0, 1) < 0.1 ? 0.0 : Uniform(rng, -lim[i].velocity, lim[i].velocity);
    }
    const double dt = Uniform(rng, 1e-3, 0.01);
    StopDecelerations(lim, v.data(), n, decel.data());
    double t_stop = 0;
    for (int i = 0; i < n; ++i) {
      EXPECT_LE(decel[i], lim[i].acceleration * (1 + 1e-12));
      t_stop = std::max(t_stop, std::abs(v[i]) / lim[i].acceleration);
    }
    std::vector<int> rest_at(n, -1);
    const std::vector<double> v0 = v;
    const int max_ticks = static_cast<int>(std::ceil(t_stop / dt)) + 2;
    for (int tick = 0; tick < max_ticks; ++tick)
      for (int i = 0; i < n; ++i) {
        const JointCommand c = StopStep(lim[i], q[i], v[i], decel[i], dt);
        ASSERT_GE(c.v * v0[i], 0.0) << "reversed, trial " << trial;
        ASSERT_LE(std::abs(c.v - v[i]), lim[i].acceleration * dt * (1 + 1e-9)) << "trial " << trial;
        ASSERT_GE(c.q, lim[i].lower);
        ASSERT_LE(c.q, lim[i].upper);
        q[i] = c.q;
        v[i] = c.v;
        if (v[i] == 0 && rest_at[i] < 0) rest_at[i] = tick;
      }
    int first = max_ticks, last = -1;
    for (int i = 0; i < n; ++i) {
      ASSERT_GE(rest_at[i], 0) << "joint " << i << " still moving after " << max_ticks << " ticks, trial " << trial;
      if (v0[i] == 0) continue;
      first = std::min(first, rest_at[i]);
      last = std::max(last, rest_at[i]);
    }
    if (last >= 0) {
      EXPECT_LE(last - first, 1) << "the joints did not stop together, trial " << trial;
    }
  }
}

}  // namespace
}  // namespace sweep::bridge
