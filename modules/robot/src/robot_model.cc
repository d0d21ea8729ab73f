#include "sweep/robot/robot_model.h"

#include <cctype>
#include <string_view>
#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <string_view>

#include "sweep/core/check.h"
#include "sweep/core/log.h"
#include "sweep/geometry/mesh_io.h"

namespace sweep::robot {

using geometry::Iso3;
using geometry::Vec3;

std::vector<std::string> RobotModelConfig::Validate() const {
  std::vector<std::string> p;
  if (!(default_velocity > 0)) p.push_back(fmt::format("default_velocity must be > 0, got {}", default_velocity));
  if (!(default_acceleration > 0))
    p.push_back(fmt::format("default_acceleration must be > 0, got {}", default_acceleration));
  if (!(max_sphere_radius_m > 0))
    p.push_back(fmt::format("max_sphere_radius_m must be > 0, got {}", max_sphere_radius_m));
  return p;
}

namespace {

Iso3 ToIso(const urdf::Pose& pose) {
  Iso3 X = Iso3::Identity();
  double qx, qy, qz, qw;
  pose.rotation.getQuaternion(qx, qy, qz, qw);
  X.linear() = geometry::Quat(qw, qx, qy, qz).normalized().toRotationMatrix();
  X.translation() = Vec3(pose.position.x, pose.position.y, pose.position.z);
  return X;
}

/// A URDF mesh filename as a file: package://PKG/REL is looked up as a folder PKG beside the
/// URDF or in one of its ancestors (or an ancestor named PKG), file:// and relative paths as
/// they are. "" when there is no such file.
std::string ResolveMeshPath(const std::string& name, const std::string& urdf_path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path base = fs::path(urdf_path).parent_path();
  if (name.rfind("package://", 0) == 0) {
    const std::string rest = name.substr(10);
    const auto slash = rest.find('/');
    if (slash == std::string::npos) return "";
    const std::string pkg = rest.substr(0, slash), rel = rest.substr(slash + 1);
    for (fs::path d = fs::absolute(base, ec); !d.empty(); d = d.parent_path()) {
      if (d.filename() == pkg && fs::is_regular_file(d / rel, ec)) return (d / rel).string();
      if (fs::is_regular_file(d / pkg / rel, ec)) return (d / pkg / rel).string();
      if (d == d.parent_path()) break;
    }
    return "";
  }
  fs::path p = name.rfind("file://", 0) == 0 ? fs::path(name.substr(7)) : fs::path(name);
  if (p.is_relative()) p = base / p;
  return fs::is_regular_file(p, ec) ? p.string() : "";
}

/// Spheres covering a mesh's surface: the occupied cells of a grid (side 2 rmax / sqrt 3, so
/// each cell's circumscribed sphere has radius rmax) over points sampled on every triangle.
void CoverMesh(const geometry::TriangleMesh& mesh, double rmax, std::vector<std::pair<Vec3, double>>& out) {
  const double cell = 2 * rmax / std::sqrt(3.0);
  const double step = cell / 4;
  std::set<std::array<long, 3>> cells;
  auto add = [&](const Vec3& p) {
    cells.insert({static_cast<long>(std::floor(p.x() / cell)), static_cast<long>(std::floor(p.y() / cell)),
                  static_cast<long>(std::floor(p.z() / cell))});
  };
  for (const auto& f : mesh.faces) {
    const Vec3& a = mesh.vertices[static_cast<std::size_t>(f[0])];
    const Vec3& b = mesh.vertices[static_cast<std::size_t>(f[1])];
    const Vec3& c = mesh.vertices[static_cast<std::size_t>(f[2])];
    const int k = std::min(2000, std::max(1, static_cast<int>(std::ceil(std::max({(b - a).norm(), (c - a).norm(), (c - b).norm()}) / step))));
    for (int i = 0; i <= k; ++i)
      for (int j = 0; i + j <= k; ++j) add(a + (b - a) * (static_cast<double>(i) / k) + (c - a) * (static_cast<double>(j) / k));
    if (cells.size() > 5000) break;  // a huge mesh in the wrong unit: enough to be conservative
  }
  for (const auto& c : cells)
    out.push_back({Vec3((c[0] + 0.5) * cell, (c[1] + 0.5) * cell, (c[2] + 0.5) * cell), rmax});
}

/// A collision primitive must be a robot part: finite, not negative, at most 10 m (a
/// 30 m cylinder, a unit mistake, would take hundreds of thousands of spheres).
void CheckCollisionSize(const urdf::Geometry& g, const std::string& link, const std::string& what) {
  constexpr double kMaxM = 10.0;
  std::vector<std::pair<const char*, double>> dims;
  if (g.type == urdf::Geometry::SPHERE) dims = {{"radius", static_cast<const urdf::Sphere&>(g).radius}};
  if (g.type == urdf::Geometry::CYLINDER) {
    const auto& c = static_cast<const urdf::Cylinder&>(g);
    dims = {{"radius", c.radius}, {"length", c.length}};
  }
  if (g.type == urdf::Geometry::BOX) {
    const auto& b = static_cast<const urdf::Box&>(g);
    dims = {{"size x", b.dim.x}, {"size y", b.dim.y}, {"size z", b.dim.z}};
  }
  if (g.type == urdf::Geometry::MESH) {
    const auto& m = static_cast<const urdf::Mesh&>(g);
    dims = {{"scale x", m.scale.x}, {"scale y", m.scale.y}, {"scale z", m.scale.z}};
  }
  for (const auto& [name, v] : dims) {
    const double bound = g.type == urdf::Geometry::MESH ? 1000.0 : kMaxM;
    SWEEP_THROW_UNLESS(std::isfinite(v) && v >= 0 && v <= bound,
                       "{}: link '{}': collision {} {} is not a robot part's (0..{} m; a unit mistake?)", what,
                       link, name, v, bound);
  }
}

/// A robot's collision model has a few hundred spheres; far more means a shape of the wrong unit,
/// and every clearance query would pay for it.
constexpr std::size_t kMaxCollisionSpheres = 20000;

/// How many spheres CoverGeometry makes for a primitive (0 for meshes: counted after covering),
/// so that a huge shape is refused before it is covered.
double CoverCount(const urdf::Geometry& g, double rmax) {
  if (g.type == urdf::Geometry::CYLINDER) {
    const auto& c = static_cast<const urdf::Cylinder&>(g);
    const double r = std::max(std::min(c.radius, rmax), 1e-9);
    const double rings = c.radius > rmax ? std::ceil(c.radius / r) : 0.0;
    return std::max(1.0, std::ceil(c.length / r)) * (2 * rings + 1) * (2 * rings + 1);
  }
  if (g.type == urdf::Geometry::BOX) {
    const auto& b = static_cast<const urdf::Box&>(g);
    double n = 1;
    for (double d : {b.dim.x, b.dim.y, b.dim.z}) n *= std::max(1.0, std::ceil(d / (2 * rmax)));
    return n;
  }
  return g.type == urdf::Geometry::SPHERE ? 1.0 : 0.0;
}

/// Spheres covering a URDF collision geometry, in the collision frame C.
void CoverGeometry(const urdf::Geometry& g, double rmax, std::vector<std::pair<Vec3, double>>& out,
                   bool& skipped, const std::string& urdf_path) {
  switch (g.type) {
    case urdf::Geometry::SPHERE:
      out.push_back({Vec3::Zero(), static_cast<const urdf::Sphere&>(g).radius});
      return;
    case urdf::Geometry::CYLINDER: {
      const auto& c = static_cast<const urdf::Cylinder&>(g);
      // Spheres of the cylinder's radius (or rings of smaller ones) along its z axis.
      const double r = std::min(c.radius, rmax);
      const int rings = c.radius > rmax ? static_cast<int>(std::ceil(c.radius / r)) : 1;
      const int along = std::max(1, static_cast<int>(std::ceil(c.length / r)));
      for (int a = 0; a < along; ++a) {
        const double z = -c.length / 2 + (a + 0.5) * c.length / along;
        if (rings == 1) {
          out.push_back({Vec3(0, 0, z), std::hypot(c.radius, c.length / (2.0 * along))});
          continue;
        }
        for (int i = -rings; i <= rings; ++i)
          for (int j = -rings; j <= rings; ++j) {
            Vec3 p(i * c.radius / rings, j * c.radius / rings, z);
            if (p.head<2>().norm() <= c.radius) out.push_back({p, r * 1.5});
          }
      }
      return;
    }
    case urdf::Geometry::BOX: {
      const auto& b = static_cast<const urdf::Box&>(g);
      const Vec3 d(b.dim.x, b.dim.y, b.dim.z);
      // A grid of cells no larger than 2 rmax a side, each covered by its circumscribed sphere.
      int cnt[3];
      Vec3 cell;
      for (int k = 0; k < 3; ++k) {
        cnt[k] = std::max(1, static_cast<int>(std::ceil(d[k] / (2 * rmax))));
        cell[k] = d[k] / cnt[k];
      }
      const double r = cell.norm() / 2;
      for (int i = 0; i < cnt[0]; ++i)
        for (int j = 0; j < cnt[1]; ++j)
          for (int k = 0; k < cnt[2]; ++k)
            out.push_back({Vec3(-d[0] / 2 + (i + 0.5) * cell[0], -d[1] / 2 + (j + 0.5) * cell[1],
                                -d[2] / 2 + (k + 0.5) * cell[2]),
                           r});
      return;
    }
    case urdf::Geometry::MESH: {
      const auto& m = static_cast<const urdf::Mesh&>(g);
      const std::string file = ResolveMeshPath(m.filename, urdf_path);
      if (file.empty()) {
        log::Debug("{}: collision mesh '{}' not found", urdf_path, m.filename);
        skipped = true;
        return;
      }
      try {
        geometry::TriangleMesh mesh = geometry::LoadMesh(file);
        const Vec3 scale(m.scale.x, m.scale.y, m.scale.z);
        for (auto& v : mesh.vertices) v = v.cwiseProduct(scale);
        CoverMesh(mesh, rmax, out);
      } catch (const std::exception& e) {
        log::Debug("{}: collision mesh '{}' not used: {}", urdf_path, file, e.what());
        skipped = true;
      }
      return;
    }
  }
}

}  // namespace

class RobotModelBuilder {
 public:
  static RobotModel Build(const urdf::ModelInterface& urdf, const RobotModelConfig& config,
                          const std::string& what) {
    const auto problems = config.Validate();
    SWEEP_THROW_UNLESS(problems.empty(), "{}: bad robot model config: {}", what,
                       fmt::join(problems, "; "));
    RobotModel m;
    m.name_ = urdf.getName();
    SWEEP_THROW_UNLESS(urdf.getRoot() != nullptr, "{}: URDF has no root link", what);
    m.root_link_ = config.root_link.empty() ? urdf.getRoot()->name : config.root_link;
    SWEEP_THROW_UNLESS(urdf.getLink(m.root_link_) != nullptr, "{}: root link '{}' not found", what,
                       m.root_link_);
    m.ee_link_ = config.ee_link.empty() ? DefaultEe(urdf, m.root_link_, what) : config.ee_link;
    auto ee = urdf.getLink(m.ee_link_);
    SWEEP_THROW_UNLESS(ee != nullptr, "{}: end-effector link '{}' not found (links: {})", what,
                       m.ee_link_, fmt::join(LinkNames(urdf), ", "));

    // The chain from the ee up to the root.
    std::vector<urdf::JointConstSharedPtr> chain;
    std::set<std::string> above;
    for (urdf::LinkConstSharedPtr l = ee; l->name != m.root_link_;) {
      SWEEP_THROW_UNLESS(above.insert(l->name).second, "{}: kinematic loop above link '{}' (it is its own ancestor)",
                         what, l->name);
      auto pj = l->parent_joint;
      SWEEP_THROW_UNLESS(pj != nullptr, "{}: link '{}' is not below root link '{}'", what,
                         m.ee_link_, m.root_link_);
      chain.push_back(pj);
      l = urdf.getLink(pj->parent_link_name);
      SWEEP_THROW_UNLESS(l != nullptr, "{}: joint '{}' has unknown parent link", what, pj->name);
    }
    std::reverse(chain.begin(), chain.end());
    std::set<std::string> chain_joints;
    Iso3 acc = Iso3::Identity();
    for (const auto& j : chain) {
      chain_joints.insert(j->name);
      const Iso3 origin = ToIso(j->parent_to_joint_origin_transform);
      if (j->type == urdf::Joint::FIXED) {
        acc = acc * origin;
        continue;
      }
      SWEEP_THROW_UNLESS(j->type == urdf::Joint::REVOLUTE || j->type == urdf::Joint::CONTINUOUS ||
                             j->type == urdf::Joint::PRISMATIC,
                         "{}: joint '{}' has an unsupported type (floating or planar); use "
                         "revolute, continuous, prismatic or fixed",
                         what, j->name);
      SWEEP_THROW_UNLESS(j->mimic == nullptr, "{}: joint '{}': mimic joints are not supported",
                         what, j->name);
      Joint out;
      out.name = j->name;
      out.type = j->type == urdf::Joint::PRISMATIC ? JointType::kPrismatic : JointType::kRevolute;
      out.continuous = j->type == urdf::Joint::CONTINUOUS;
      out.X_PJ = acc * origin;
      Vec3 axis(j->axis.x, j->axis.y, j->axis.z);
      SWEEP_THROW_UNLESS(axis.norm() > 1e-9, "{}: joint '{}' has a zero axis", what, j->name);
      out.axis = axis.normalized();
      if (j->limits) {
        if (!out.continuous) {
          out.lower = j->limits->lower;
          out.upper = j->limits->upper;
          SWEEP_THROW_UNLESS(out.lower <= out.upper, "{}: joint '{}' has lower {} > upper {}",
                             what, j->name, out.lower, out.upper);
        }
        out.velocity = j->limits->velocity > 0 ? j->limits->velocity : config.default_velocity;
      } else {
        out.velocity = config.default_velocity;
      }
      out.acceleration = config.default_acceleration;
      m.joints_.push_back(out);
      acc = Iso3::Identity();
      SWEEP_THROW_UNLESS(m.num_joints() <= kMaxDof, "{}: chain to '{}' has more than {} joints",
                         what, m.ee_link_, kMaxDof);
    }
    m.X_LE_ = acc;

    // Collision spheres: every link hanging off the chain through fixed joints only.
    std::function<void(const urdf::Link&, int, const Iso3&)> visit =
        [&](const urdf::Link& link, int body, const Iso3& X_BL) {
          for (const auto& c : link.collision_array) {
            if (!c || !c->geometry) continue;
            std::vector<std::pair<Vec3, double>> sph;
            bool skipped = false;
            CheckCollisionSize(*c->geometry, link.name, what);
            const double more = CoverCount(*c->geometry, config.max_sphere_radius_m);
            SWEEP_THROW_UNLESS(static_cast<double>(m.spheres_.size()) + more <= kMaxCollisionSpheres,
                               "{}: link '{}': its collision shape needs {:.0f} spheres of radius <= {} m, the "
                               "robot would have more than {} (shapes of metres where centimetres were meant?)",
                               what, link.name, more, config.max_sphere_radius_m, kMaxCollisionSpheres);
            CoverGeometry(*c->geometry, config.max_sphere_radius_m, sph, skipped, what);
            SWEEP_THROW_UNLESS(m.spheres_.size() + sph.size() <= kMaxCollisionSpheres,
                               "{}: link '{}': its collision mesh needs {} spheres of radius <= {} m, the robot "
                               "would have more than {}", what, link.name, sph.size(), config.max_sphere_radius_m,
                               kMaxCollisionSpheres);
            if (skipped) ++m.skipped_meshes_;
            const Iso3 X_BC = X_BL * ToIso(c->origin);
            for (const auto& [p, r] : sph) m.spheres_.push_back({body, X_BC * p, r, link.name});
          }
          for (const auto& cj : link.child_joints) {
            auto child = urdf.getLink(cj->child_link_name);
            if (!child) continue;
            const Iso3 origin = ToIso(cj->parent_to_joint_origin_transform);
            if (cj->type == urdf::Joint::FIXED) {
              visit(*child, body, X_BL * origin);
            } else if (chain_joints.count(cj->name)) {
              visit(*child, m.JointIndex(cj->name), Iso3::Identity());
            }
            // Movable joints off the chain (fingers, legs) are not modelled.
          }
        };
    visit(*urdf.getLink(m.root_link_), -1, Iso3::Identity());
    if (m.skipped_meshes_ > 0)
      log::Debug("{}: {} mesh collision elements not converted to spheres", what, m.skipped_meshes_);
    // A moving body without usable collision geometry (no <collision>, or meshes that are not
    // there) gets a capsule along the chain from its joint to the next one (or to the end
    // effector), so that clearance is never measured on nothing.
    if (config.fallback_link_radius_m > 0) {
      std::vector<std::string> covered;
      const double r = config.fallback_link_radius_m;
      for (int b = 0; b < m.num_joints(); ++b) {
        bool has = false;
        for (const auto& sp : m.spheres_) has |= sp.body == b;
        if (has) continue;
        const Vec3 end = b + 1 < m.num_joints() ? m.joints_[static_cast<std::size_t>(b + 1)].X_PJ.translation()
                                                : m.X_LE_.translation();
        const double len = end.norm();
        if (len < 1e-6) continue;
        const int k = std::max(1, static_cast<int>(std::ceil(len / r)));
        SWEEP_THROW_UNLESS(m.spheres_.size() + static_cast<std::size_t>(k) + 1 <= kMaxCollisionSpheres,
                           "{}: the capsule along joint '{}' ({:.2f} m long) would give the robot more than {} "
                           "collision spheres", what, m.joints_[static_cast<std::size_t>(b)].name, len,
                           kMaxCollisionSpheres);
        for (int i = 0; i <= k; ++i)
          m.spheres_.push_back({b, end * (static_cast<double>(i) / k), r, "segment:" + m.joints_[static_cast<std::size_t>(b)].name});
        covered.push_back(m.joints_[static_cast<std::size_t>(b)].name);
      }
      if (!covered.empty())
        log::Warn("{}: the links moved by {} have no usable collision geometry; approximated by capsules of "
                  "radius {:.3f} m along the chain", what, fmt::join(covered, ", "), r);
    }
    m.DetectPlanarBase();
    return m;
  }

 private:
  static std::vector<std::string> LinkNames(const urdf::ModelInterface& urdf) {
    std::vector<urdf::LinkSharedPtr> links;
    urdf.getLinks(links);
    std::vector<std::string> names;
    for (const auto& l : links) names.push_back(l->name);
    return names;
  }

  static std::string DefaultEe(const urdf::ModelInterface& urdf, const std::string& root,
                               const std::string& what) {
    if (urdf.getLink("probe_tip")) return "probe_tip";
    // The leaf with the most movable joints above it; must be unique.
    std::vector<std::pair<int, std::string>> leaves;
    std::function<void(const urdf::Link&, int)> walk = [&](const urdf::Link& l, int depth) {
      if (l.child_joints.empty()) leaves.push_back({depth, l.name});
      for (const auto& cj : l.child_joints) {
        auto child = urdf.getLink(cj->child_link_name);
        if (child) walk(*child, depth + (cj->type == urdf::Joint::FIXED ? 0 : 1));
      }
    };
    walk(*urdf.getLink(root), 0);
    std::sort(leaves.rbegin(), leaves.rend());
    SWEEP_THROW_UNLESS(!leaves.empty(), "{}: no leaf link below '{}'", what, root);
    if (leaves.size() > 1 && leaves[0].first == leaves[1].first) {
      std::vector<std::string> tied;
      for (const auto& l : leaves)
        if (l.first == leaves[0].first) tied.push_back(l.second);
      SWEEP_THROW(Status::kInvalidArgument,
                  "{}: end-effector link not given and ambiguous; pass one of: {}", what,
                  fmt::join(tied, ", "));
    }
    return leaves[0].second;
  }
};

namespace {

// Bounds a URDF's XML before urdfdom sees it: TinyXML recurses per nesting level (a deeply
// nested file overflows the stack) and urdfdom's tree building is quadratic in the links.
// A real robot's URDF nests about 5 deep and has at most a few hundred links.
constexpr int kMaxXmlDepth = 64;
constexpr std::size_t kMaxUrdfLinks = 2000;
constexpr std::size_t kMaxUrdfBytes = 16u << 20;

void CheckUrdfShape(const std::string& xml, const std::string& what) {
  SWEEP_THROW_UNLESS(xml.size() <= kMaxUrdfBytes, "{}: URDF of {} bytes exceeds the limit of {} bytes", what,
                     xml.size(), kMaxUrdfBytes);
  // Malformed markup (an unterminated tag or comment) ends the scan: urdfdom reports it.
  const std::size_t n = xml.size();
  auto skip_to = [&](std::size_t from, std::string_view end) {
    const std::size_t j = xml.find(end, from);
    return j == std::string::npos ? n : j + end.size();
  };
  int depth = 0;
  std::size_t links = 0;
  for (std::size_t i = xml.find('<'); i < n; i = xml.find('<', i)) {
    const std::string_view rest(xml.data() + i, n - i);
    if (rest.starts_with("<!--")) {
      i = skip_to(i + 4, "-->");
    } else if (rest.starts_with("<![CDATA[")) {
      i = skip_to(i + 9, "]]>");
    } else if (rest.starts_with("<?")) {
      i = skip_to(i + 2, "?>");
    } else if (rest.starts_with("<!")) {
      i = skip_to(i + 2, ">");
    } else if (rest.starts_with("</")) {
      --depth;
      i = skip_to(i + 2, ">");
    } else {
      std::size_t j = i + 1;
      char quote = 0;
      for (; j < n; ++j) {
        const char c = xml[j];
        if (quote) {
          if (c == quote) quote = 0;
        } else if (c == '"' || c == '\'') {
          quote = c;
        } else if (c == '>') {
          break;
        }
      }
      if (j >= n) break;
      if (rest.starts_with("<link") && !std::isalnum(static_cast<unsigned char>(xml[i + 5])))
        SWEEP_THROW_UNLESS(++links <= kMaxUrdfLinks, "{}: more than {} links (a robot has a few hundred at most)",
                           what, kMaxUrdfLinks);
      if (xml[j - 1] != '/') {
        SWEEP_THROW_UNLESS(++depth <= kMaxXmlDepth, "{}: XML nested more than {} levels deep at byte {}", what,
                           kMaxXmlDepth, i);
      }
      i = j + 1;
    }
  }
}

}  // namespace

RobotModel RobotModel::FromUrdfString(const std::string& xml, const RobotModelConfig& config,
                                      const std::string& what) {
  SWEEP_THROW_UNLESS(xml.find("<robot") != std::string::npos,
                     "{}: not a URDF document (no <robot> element)", what);
  CheckUrdfShape(xml, what);
  // urdfdom reports parse problems on stderr through console_bridge; we report them ourselves
  // in one line (docs/interfaces.md#exit-codes).
  console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_NONE);
  urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDF(xml);
  SWEEP_THROW_UNLESS(urdf != nullptr, "{}: not a valid URDF (urdfdom failed to parse it)", what);
  // urdfdom accepts a joint whose child is its own ancestor; every walk below would then loop
  // (the fuzzer found one that ran out of memory). A kinematic tree reaches each link once.
  SWEEP_THROW_UNLESS(urdf->getRoot() != nullptr, "{}: URDF has no root link", what);
  std::set<std::string> seen;
  for (std::vector<urdf::LinkConstSharedPtr> stack{urdf->getRoot()}; !stack.empty();) {
    const auto l = stack.back();
    stack.pop_back();
    SWEEP_THROW_UNLESS(seen.insert(l->name).second, "{}: kinematic loop: link '{}' is reached twice from the root",
                       what, l->name);
    for (const auto& cj : l->child_joints) {
      if (auto child = urdf->getLink(cj->child_link_name)) stack.push_back(child);
    }
  }
  return RobotModelBuilder::Build(*urdf, config, what);
}

RobotModel RobotModel::FromUrdfFile(const std::string& path, const RobotModelConfig& config) {
  std::ifstream in(path);
  SWEEP_THROW_UNLESS(in.good(), "cannot open URDF file '{}'", path);
  std::stringstream ss;
  ss << in.rdbuf();
  return FromUrdfString(ss.str(), config, path);
}

void RobotModel::DetectPlanarBase() {
  auto is = [&](int i, JointType t, const Vec3& axis) {
    const Joint& j = joints_[static_cast<std::size_t>(i)];
    return j.type == t && (j.X_PJ.linear() * j.axis - axis).norm() < 1e-9 &&
           j.X_PJ.linear().isApprox(Eigen::Matrix3d::Identity(), 1e-9);
  };
  planar_base_ = num_joints() >= 3 && is(0, JointType::kPrismatic, Vec3::UnitX()) &&
                 is(1, JointType::kPrismatic, Vec3::UnitY()) &&
                 is(2, JointType::kRevolute, Vec3::UnitZ()) &&
                 joints_[0].X_PJ.translation().isZero(1e-12) &&
                 joints_[1].X_PJ.translation().isZero(1e-12) &&
                 joints_[2].X_PJ.translation().head<2>().isZero(1e-12);
}

void RobotModel::AddPlanarBase(double velocity_xy, double velocity_yaw, double range_xy_m, double mount_height_m) {
  SWEEP_THROW_UNLESS(mount_height_m >= 0 && mount_height_m <= 3, "robot '{}': mount height must be in [0, 3] m, got {}",
                     name_, mount_height_m);
  SWEEP_THROW_UNLESS(!planar_base_, "robot '{}' already has a planar base ({}, {}, {})", name_,
                     joints_[0].name, joints_[1].name, joints_[2].name);
  SWEEP_THROW_UNLESS(num_joints() + 3 <= kMaxDof, "robot '{}': {} joints + planar base exceed {}",
                     name_, num_joints(), kMaxDof);
  SWEEP_THROW_UNLESS(velocity_xy > 0 && velocity_yaw > 0 && range_xy_m > 0,
                     "planar base velocities and range must be > 0, got {}, {}, {}", velocity_xy,
                     velocity_yaw, range_xy_m);
  for (const char* n : {"base_x", "base_y", "base_yaw"})
    SWEEP_THROW_UNLESS(JointIndex(n) < 0, "robot '{}' already has a joint named '{}'", name_, n);
  std::vector<Joint> base(3);
  base[0].name = "base_x";
  base[0].type = JointType::kPrismatic;
  base[0].axis = Vec3::UnitX();
  base[1].name = "base_y";
  base[1].type = JointType::kPrismatic;
  base[1].axis = Vec3::UnitY();
  for (int i = 0; i < 2; ++i) {
    base[i].lower = -range_xy_m;
    base[i].upper = range_xy_m;
    base[i].velocity = velocity_xy;
  }
  base[2].name = "base_yaw";
  base[2].continuous = true;
  base[2].velocity = velocity_yaw;
  for (auto& b : base) b.acceleration = joints_.empty() ? 5.0 : joints_[0].acceleration;
  joints_.insert(joints_.begin(), base.begin(), base.end());
  // Spheres shift by three bodies; root-attached ones (-1) now ride on base_yaw (index 2).
  for (auto& s : spheres_) s.body += 3;
  // The mount: the root link (its spheres and the first joint's frame) lifted above the base.
  if (mount_height_m > 0) {
    const geometry::Iso3 lift(Eigen::Translation3d(0, 0, mount_height_m));
    if (joints_.size() > 3) joints_[3].X_PJ = lift * joints_[3].X_PJ;
    for (auto& s : spheres_)
      if (s.body == 2) s.center.z() += mount_height_m;
  }
  planar_base_ = true;
}

std::vector<std::string> BodyDofConfig::Validate() const {
  std::vector<std::string> p;
  auto range = [&](const char* what, double lo, double hi) {
    if (!(std::isfinite(lo) && std::isfinite(hi) && lo <= 0 && 0 <= hi))
      p.push_back(fmt::format("{} range must be finite and contain 0, got [{}, {}]", what, lo, hi));
  };
  range("base_z", z_min_m, z_max_m);
  range("base_pitch", pitch_min_rad, pitch_max_rad);
  range("base_roll", roll_min_rad, roll_max_rad);
  if (!(std::abs(pitch_min_rad) < M_PI / 2 && std::abs(pitch_max_rad) < M_PI / 2))
    p.push_back(fmt::format("base_pitch limits must be within +-90 degrees, got [{}, {}]", pitch_min_rad, pitch_max_rad));
  if (!(pivot_height_m >= 0) || !std::isfinite(pivot_height_m))
    p.push_back(fmt::format("pivot_height_m must be >= 0, got {}", pivot_height_m));
  if (!(velocity_z > 0)) p.push_back(fmt::format("velocity_z must be > 0, got {}", velocity_z));
  if (!(velocity_angular > 0)) p.push_back(fmt::format("velocity_angular must be > 0, got {}", velocity_angular));
  return p;
}

void RobotModel::AddBodyDofs(const BodyDofConfig& config) {
  const auto problems = config.Validate();
  SWEEP_THROW_UNLESS(problems.empty(), "bad body degrees of freedom: {}", fmt::join(problems, "; "));
  SWEEP_THROW_UNLESS(planar_base_, "robot '{}': body degrees of freedom need a planar base", name_);
  SWEEP_THROW_UNLESS(!body_dofs_, "robot '{}' already has body degrees of freedom", name_);
  SWEEP_THROW_UNLESS(num_joints() + 3 <= kMaxDof, "robot '{}': {} joints and 3 body joints exceed {}", name_,
                     num_joints(), kMaxDof);
  // Which links stand on the floor: a sphere reaching within ground_height_m of z = 0 with
  // every joint at zero (their spheres hang off base_yaw, body 2).
  std::set<std::string> feet;
  for (const auto& s : spheres_)
    if (s.body == 2 && s.center.z() - s.radius <= config.ground_height_m) feet.insert(s.link);
  const double h = config.pivot_height_m;
  std::array<Joint, 3> body;
  body[0].name = "base_z";
  body[0].type = JointType::kPrismatic;
  body[0].axis = Vec3::UnitZ();
  body[0].X_PJ = Iso3(Eigen::Translation3d(0, 0, h));
  body[0].lower = config.z_min_m;
  body[0].upper = config.z_max_m;
  body[0].velocity = config.velocity_z;
  body[1].name = "base_pitch";
  body[1].axis = Vec3::UnitY();
  body[1].lower = config.pitch_min_rad;
  body[1].upper = config.pitch_max_rad;
  body[1].velocity = config.velocity_angular;
  body[2].name = "base_roll";
  body[2].axis = Vec3::UnitX();
  body[2].lower = config.roll_min_rad;
  body[2].upper = config.roll_max_rad;
  body[2].velocity = config.velocity_angular;
  for (auto& b : body) b.acceleration = joints_[0].acceleration;
  const Iso3 down(Eigen::Translation3d(0, 0, -h));
  if (num_joints() > 3) {
    joints_[3].X_PJ = down * joints_[3].X_PJ;
  } else {
    X_LE_ = down * X_LE_;
  }
  joints_.insert(joints_.begin() + 3, body.begin(), body.end());
  for (auto& s : spheres_) {
    if (s.body >= 3) {
      s.body += 3;
    } else if (s.body == 2 && !feet.count(s.link)) {
      s.body = 5;  // the trunk and what is fixed to it ride on the body
      s.center = down * s.center;
    }
  }
  body_dofs_ = true;
}

void RobotModel::AddCollisionSphere(const CollisionSphere& s) {
  SWEEP_THROW_UNLESS(s.body >= -1 && s.body < num_joints(), "collision sphere body {} out of range",
                     s.body);
  SWEEP_THROW_UNLESS(s.radius > 0 && s.center.allFinite(), "collision sphere radius must be > 0");
  spheres_.push_back(s);
}

std::vector<std::string> RobotModel::joint_names() const {
  std::vector<std::string> n;
  for (const auto& j : joints_) n.push_back(j.name);
  return n;
}

int RobotModel::JointIndex(const std::string& name) const {
  for (int i = 0; i < num_joints(); ++i)
    if (joints_[static_cast<std::size_t>(i)].name == name) return i;
  return -1;
}

Eigen::VectorXd RobotModel::MidConfiguration() const {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(num_joints());
  for (int i = 0; i < num_joints(); ++i) {
    const Joint& j = joints_[static_cast<std::size_t>(i)];
    if (j.bounded()) q[i] = 0.5 * (j.lower + j.upper);
  }
  return q;
}

void RobotModel::Clamp(double* q) const {
  for (int i = 0; i < num_joints(); ++i) {
    const Joint& j = joints_[static_cast<std::size_t>(i)];
    q[i] = std::clamp(q[i], j.lower, j.upper);
  }
}

}  // namespace sweep::robot
