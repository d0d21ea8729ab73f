#include "sweep/motion/reachability.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>

#include <unistd.h>

#include "sweep/core/check.h"
#include "sweep/core/crc32.h"
#include "sweep/core/log.h"
#include "sweep/robot/kinematics.h"

namespace sweep::motion {

using geometry::Vec3;

namespace {

constexpr char kMagic[4] = {'S', 'W', 'R', 'M'};
constexpr std::uint32_t kVersion = 1;

const std::array<Vec3, ReachabilityMap::kDirections>& Directions() {
  // A Fibonacci lattice: kDirections points spread evenly over the unit sphere.
  static const auto dirs = [] {
    std::array<Vec3, ReachabilityMap::kDirections> d;
    const double golden = M_PI * (3.0 - std::sqrt(5.0));
    for (int i = 0; i < ReachabilityMap::kDirections; ++i) {
      const double z = 1.0 - (2.0 * i + 1.0) / ReachabilityMap::kDirections;
      const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
      d[static_cast<std::size_t>(i)] = Vec3(r * std::cos(golden * i), r * std::sin(golden * i), z);
    }
    return d;
  }();
  return dirs;
}

template <typename T>
void Put(std::string& out, const T& v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof(T));
}

template <typename T>
T Get(const std::string& in, std::size_t& at, const std::string& what) {
  SWEEP_THROW_UNLESS(at + sizeof(T) <= in.size(), "{}: reachability map truncated at byte {}", what, at);
  T v;
  std::memcpy(&v, in.data() + at, sizeof(T));
  at += sizeof(T);
  return v;
}

}  // namespace

std::vector<std::string> ReachabilityConfig::Validate() const {
  std::vector<std::string> p;
  if (!(cell_m >= 0.01 && cell_m <= 0.5)) p.push_back(fmt::format("cell_m must be in [0.01, 0.5], got {}", cell_m));
  if (samples < 1000 || samples > 50'000'000)
    p.push_back(fmt::format("samples must be in [1000, 50000000], got {}", samples));
  if (dilate_cells < 0 || dilate_cells > 3) p.push_back(fmt::format("dilate_cells must be in [0, 3], got {}", dilate_cells));
  if (!(axis_tolerance_rad >= 0 && axis_tolerance_rad <= M_PI / 2))
    p.push_back(fmt::format("axis_tolerance_rad must be in [0, pi/2], got {}", axis_tolerance_rad));
  return p;
}

int ReachabilityMap::DirectionBin(const Vec3& a) {
  const auto& d = Directions();
  int best = 0;
  double best_dot = -2;
  for (int i = 0; i < kDirections; ++i) {
    const double c = d[static_cast<std::size_t>(i)].dot(a);
    if (c > best_dot) {
      best_dot = c;
      best = i;
    }
  }
  return best;
}

Vec3 ReachabilityMap::Direction(int b) { return Directions()[static_cast<std::size_t>(b)]; }

std::uint32_t ReachabilityMap::Fingerprint(const robot::RobotModel& model, const ReachabilityConfig& config) {
  std::string bytes;
  Put(bytes, kVersion);
  for (const auto& j : model.joints()) {
    Put(bytes, static_cast<int>(j.type));
    Put(bytes, static_cast<int>(j.continuous));
    for (int k = 0; k < 16; ++k) Put(bytes, j.X_PJ.matrix().data()[k]);
    for (int k = 0; k < 3; ++k) Put(bytes, j.axis[k]);
    Put(bytes, j.lower);
    Put(bytes, j.upper);
  }
  for (int k = 0; k < 16; ++k) Put(bytes, model.X_LE().matrix().data()[k]);
  Put(bytes, config.cell_m);
  Put(bytes, config.samples);
  Put(bytes, config.axis_tolerance_rad);
  Put(bytes, config.seed);
  Put(bytes, config.dilate_cells);
  return Crc32(bytes.data(), bytes.size());
}

ReachabilityMap ReachabilityMap::Build(const robot::RobotModel& model, const ReachabilityConfig& config,
                                       const StopCondition& stop) {
  const auto problems = config.Validate();
  SWEEP_THROW_UNLESS(problems.empty(), "bad reachability map config: {}", fmt::join(problems, "; "));
  SWEEP_THROW_UNLESS(model.has_planar_base(), "robot '{}' has no planar base: a reachability map places a base",
                     model.name());
  const int n = model.num_joints();
  std::mt19937 rng(config.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  robot::KinematicsWorkspace ws(model);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(n);
  std::vector<std::pair<Vec3, Vec3>> tool;
  tool.reserve(static_cast<std::size_t>(config.samples));
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  for (int s = 0; s < config.samples; ++s) {
    if ((s & 4095) == 0 && stop.should_stop()) break;
    for (int j = 3; j < n; ++j) {
      const auto& jt = model.joint(j);
      if (jt.bounded())
        q[j] = jt.lower + u(rng) * (jt.upper - jt.lower);
      else
        q[j] = jt.type == robot::JointType::kRevolute ? -M_PI + 2 * M_PI * u(rng) : 0.0;
    }
    robot::ForwardKinematics(model, q.data(), ws);
    const Vec3 p = ws.X_WE.translation();
    tool.emplace_back(p, ws.X_WE.linear().col(2));
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  SWEEP_THROW_UNLESS(!tool.empty(), "reachability map of '{}': stopped before the first sample", model.name());
  ReachabilityMap m;
  m.cell_ = config.cell_m;
  m.samples_ = static_cast<int>(tool.size());
  m.fingerprint_ = Fingerprint(model, config);
  m.origin_ = lo - Vec3::Constant((0.5 + config.dilate_cells) * m.cell_);
  const Vec3 ext = (hi + Vec3::Constant(config.dilate_cells * m.cell_) - m.origin_) / m.cell_;
  m.nx_ = static_cast<int>(std::floor(ext.x())) + 1;
  m.ny_ = static_cast<int>(std::floor(ext.y())) + 1;
  m.nz_ = static_cast<int>(std::floor(ext.z())) + 1;
  SWEEP_THROW_UNLESS(static_cast<double>(m.nx_) * m.ny_ * m.nz_ <= 64e6,
                     "reachability map of '{}': the arm reaches over {:.3g} x {:.3g} x {:.3g} m, too large for "
                     "cells of {} m (is the URDF in millimetres?)", model.name(), hi.x() - lo.x(),
                     hi.y() - lo.y(), hi.z() - lo.z(), m.cell_);
  m.bits_.assign(static_cast<std::size_t>(m.nx_) * m.ny_ * m.nz_, 0);
  const double cos_tol = std::cos(config.axis_tolerance_rad);
  const auto& dirs = Directions();
  for (const auto& [p, a] : tool) {
    std::uint64_t mask = std::uint64_t{1} << DirectionBin(a);
    for (int b = 0; b < kDirections; ++b)
      if (dirs[static_cast<std::size_t>(b)].dot(a) >= cos_tol) mask |= std::uint64_t{1} << b;
    const long c = m.Cell(p);
    if (c >= 0) m.bits_[static_cast<std::size_t>(c)] |= mask;
  }
  // Dilation: a cell takes the directions of its neighbours within dilate_cells (the samples
  // are sparse; IK confirms what the map suggests).
  for (int r = 0; r < config.dilate_cells; ++r) {
    for (int axis = 0; axis < 3; ++axis) {
      const std::vector<std::uint64_t> src = m.bits_;
      const long stride = axis == 0 ? 1 : axis == 1 ? m.nx_ : static_cast<long>(m.nx_) * m.ny_;
      const int len = axis == 0 ? m.nx_ : axis == 1 ? m.ny_ : m.nz_;
      for (long c = 0; c < static_cast<long>(src.size()); ++c) {
        const int at = static_cast<int>((c / stride) % len);
        std::uint64_t v = src[static_cast<std::size_t>(c)];
        if (at > 0) v |= src[static_cast<std::size_t>(c - stride)];
        if (at + 1 < len) v |= src[static_cast<std::size_t>(c + stride)];
        m.bits_[static_cast<std::size_t>(c)] = v;
      }
    }
  }
  for (int ix = 0; ix < m.nx_; ++ix)
    for (int iy = 0; iy < m.ny_; ++iy)
      for (int iz = 0; iz < m.nz_; ++iz) {
        if (!m.bits_[static_cast<std::size_t>((static_cast<long>(iz) * m.ny_ + iy) * m.nx_ + ix)]) continue;
        // The cell's farthest corner from the base's vertical axis.
        const double x0 = m.origin_.x() + ix * m.cell_, y0 = m.origin_.y() + iy * m.cell_;
        const double fx = std::max(std::abs(x0), std::abs(x0 + m.cell_));
        const double fy = std::max(std::abs(y0), std::abs(y0 + m.cell_));
        m.reach_radius_ = std::max(m.reach_radius_, std::hypot(fx, fy));
      }
  return m;
}

long ReachabilityMap::Cell(const Vec3& p) const {
  const Vec3 g = (p - origin_) / cell_;
  if (!(g.x() >= 0 && g.y() >= 0 && g.z() >= 0)) return -1;
  const int ix = static_cast<int>(g.x()), iy = static_cast<int>(g.y()), iz = static_cast<int>(g.z());
  if (ix >= nx_ || iy >= ny_ || iz >= nz_) return -1;
  return (static_cast<long>(iz) * ny_ + iy) * nx_ + ix;
}

bool ReachabilityMap::Reachable(const Vec3& p_B, const Vec3& axis_B) const {
  return Reachable(p_B, DirectionBin(axis_B));
}

bool ReachabilityMap::Reachable(const Vec3& p_B, int direction_bin) const {
  const long c = Cell(p_B);
  if (c < 0) return false;
  return (bits_[static_cast<std::size_t>(c)] >> direction_bin) & 1u;
}

bool ReachabilityMap::ReachableFrom(double x, double y, double yaw, const ToolTarget& t) const {
  const double c = std::cos(yaw), s = std::sin(yaw);
  const double dx = t.p_W.x() - x, dy = t.p_W.y() - y;
  const Vec3 p(c * dx + s * dy, -s * dx + c * dy, t.p_W.z());
  const Vec3 a(c * t.axis_W.x() + s * t.axis_W.y(), -s * t.axis_W.x() + c * t.axis_W.y(), t.axis_W.z());
  return Reachable(p, a);
}

std::size_t ReachabilityMap::marked_bins() const {
  std::size_t c = 0;
  for (auto b : bits_) c += static_cast<std::size_t>(__builtin_popcountll(b));
  return c;
}

std::string ReachabilityMap::Serialize() const {
  std::string out(kMagic, 4);
  Put(out, kVersion);
  Put(out, fingerprint_);
  Put(out, nx_);
  Put(out, ny_);
  Put(out, nz_);
  Put(out, cell_);
  for (int k = 0; k < 3; ++k) Put(out, origin_[k]);
  Put(out, reach_radius_);
  Put(out, samples_);
  out.append(reinterpret_cast<const char*>(bits_.data()), bits_.size() * sizeof(std::uint64_t));
  Put(out, Crc32(out.data(), out.size()));
  return out;
}

ReachabilityMap ReachabilityMap::Deserialize(const std::string& bytes, const std::string& what) {
  SWEEP_THROW_UNLESS(bytes.size() >= 8 && std::memcmp(bytes.data(), kMagic, 4) == 0,
                     "{}: not a sweep reachability map", what);
  SWEEP_THROW_UNLESS(bytes.size() >= 4 + sizeof(std::uint32_t), "{}: reachability map truncated", what);
  std::uint32_t stored;
  std::memcpy(&stored, bytes.data() + bytes.size() - 4, 4);
  SWEEP_THROW_UNLESS(Crc32(bytes.data(), bytes.size() - 4) == stored, "{}: reachability map checksum mismatch", what);
  std::size_t at = 4;
  SWEEP_THROW_UNLESS(Get<std::uint32_t>(bytes, at, what) == kVersion, "{}: reachability map of another version", what);
  ReachabilityMap m;
  m.fingerprint_ = Get<std::uint32_t>(bytes, at, what);
  m.nx_ = Get<int>(bytes, at, what);
  m.ny_ = Get<int>(bytes, at, what);
  m.nz_ = Get<int>(bytes, at, what);
  m.cell_ = Get<double>(bytes, at, what);
  for (int k = 0; k < 3; ++k) m.origin_[k] = Get<double>(bytes, at, what);
  m.reach_radius_ = Get<double>(bytes, at, what);
  m.samples_ = Get<int>(bytes, at, what);
  SWEEP_THROW_UNLESS(m.nx_ > 0 && m.ny_ > 0 && m.nz_ > 0 && m.cell_ > 0 && std::isfinite(m.cell_) &&
                         m.origin_.allFinite() && std::isfinite(m.reach_radius_),
                     "{}: reachability map header is invalid", what);
  const double cells = static_cast<double>(m.nx_) * m.ny_ * m.nz_;
  SWEEP_THROW_UNLESS(cells * 8 + at + 4 == static_cast<double>(bytes.size()),
                     "{}: reachability map holds {} bytes of cells, its header says {} cells", what,
                     bytes.size() - at - 4, cells);
  m.bits_.resize(static_cast<std::size_t>(cells));
  std::memcpy(m.bits_.data(), bytes.data() + at, m.bits_.size() * sizeof(std::uint64_t));
  return m;
}

std::string ReachabilityMap::DefaultCacheDir() {
  if (const char* d = std::getenv("SWEEP_CACHE_DIR"); d && *d) return d;
  if (const char* d = std::getenv("XDG_CACHE_HOME"); d && *d) return (std::filesystem::path(d) / "sweep").string();
  if (const char* h = std::getenv("HOME"); h && *h) return (std::filesystem::path(h) / ".cache" / "sweep").string();
  return "";
}

ReachabilityMap ReachabilityMap::LoadOrBuild(const robot::RobotModel& model, const ReachabilityConfig& config,
                                             const std::string& cache_dir, const StopCondition& stop) {
  if (cache_dir.empty()) return Build(model, config, stop);
  const std::uint32_t fp = Fingerprint(model, config);
  const std::filesystem::path file = std::filesystem::path(cache_dir) / fmt::format("reach-{:08x}.bin", fp);
  std::error_code ec;
  if (std::filesystem::is_regular_file(file, ec)) {
    std::ifstream in(file, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    try {
      ReachabilityMap m = Deserialize(bytes, file.string());
      if (m.fingerprint_ == fp) {
        log::Debug("reachability map of '{}' read from {}", model.name(), file.string());
        return m;
      }
      log::Warn("{}: fingerprint {:08x} differs from the robot's {:08x}; rebuilding", file.string(), m.fingerprint_, fp);
    } catch (const Error& e) {
      log::Warn("{}; rebuilding", e.what());
    }
  }
  ReachabilityMap m = Build(model, config, stop);
  if (m.samples_ < config.samples) return m;  // stopped early: not worth keeping
  std::filesystem::create_directories(cache_dir, ec);
  const std::filesystem::path tmp = file.string() + fmt::format(".tmp{}", ::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    const std::string bytes = m.Serialize();
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) {
      log::Warn("reachability map not cached: cannot write {}", tmp.string());
      std::filesystem::remove(tmp, ec);
      return m;
    }
  }
  std::filesystem::rename(tmp, file, ec);
  if (ec) {
    log::Warn("reachability map not cached: {}: {}", file.string(), ec.message());
    std::filesystem::remove(tmp, ec);
  }
  return m;
}

}  // namespace sweep::motion
