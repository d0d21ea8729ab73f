#include "sweep/perception/synth.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <random>

#include <nlohmann/json.hpp>

#include "sweep/core/check.h"
#include "sweep/geometry/image.h"

namespace sweep::perception {
namespace fs = std::filesystem;
using geometry::Iso3;
using geometry::Vec3;

namespace {

constexpr double kDepthScale = 5000.0;

Iso3 At(const Vec3& p, const Eigen::Matrix3d& R = Eigen::Matrix3d::Identity()) {
  Iso3 X = Iso3::Identity();
  X.linear() = R;
  X.translation() = p;
  return X;
}

Eigen::Matrix3d RotZ(double a) { return Eigen::AngleAxisd(a, Vec3::UnitZ()).toRotationMatrix(); }
// Cylinder axis (local z) along world x / y.
Eigen::Matrix3d AxisX() { return Eigen::AngleAxisd(M_PI / 2, Vec3::UnitY()).toRotationMatrix(); }
Eigen::Matrix3d AxisY() { return Eigen::AngleAxisd(-M_PI / 2, Vec3::UnitX()).toRotationMatrix(); }

// Nearest hit t > eps of the ray o + t d (local frame) with a primitive; normal in local frame.
bool HitBox(const Vec3& o, const Vec3& d, const Vec3& h, double* t, Vec3* n) {
  double t0 = -std::numeric_limits<double>::infinity(), t1 = std::numeric_limits<double>::infinity();
  int axis0 = -1;
  double sign0 = 0;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-15) {
      if (std::abs(o[k]) > h[k]) return false;
      continue;
    }
    double a = (-h[k] - o[k]) / d[k], b = (h[k] - o[k]) / d[k];
    double s = -1;
    if (a > b) {
      std::swap(a, b);
      s = 1;
    }
    if (a > t0) {
      t0 = a;
      axis0 = k;
      sign0 = s;
    }
    t1 = std::min(t1, b);
  }
  if (t0 > t1 || t0 <= 1e-9 || axis0 < 0) return false;
  *t = t0;
  *n = Vec3::Zero();
  (*n)[axis0] = sign0;
  return true;
}

bool HitCylinder(const Vec3& o, const Vec3& d, double r, double hl, double* t, Vec3* n) {
  double best = std::numeric_limits<double>::infinity();
  Vec3 bn;
  const double a = d.x() * d.x() + d.y() * d.y();
  if (a > 1e-15) {
    const double b = 2 * (o.x() * d.x() + o.y() * d.y()), c = o.x() * o.x() + o.y() * o.y() - r * r;
    const double disc = b * b - 4 * a * c;
    if (disc >= 0) {
      const double s = std::sqrt(disc);
      for (double tt : {(-b - s) / (2 * a), (-b + s) / (2 * a)}) {
        if (tt <= 1e-9 || tt >= best) continue;
        const Vec3 p = o + tt * d;
        if (std::abs(p.z()) > hl) continue;
        best = tt;
        bn = Vec3(p.x(), p.y(), 0).normalized();
      }
    }
  }
  if (std::abs(d.z()) > 1e-15) {
    for (double zc : {-hl, hl}) {
      const double tt = (zc - o.z()) / d.z();
      if (tt <= 1e-9 || tt >= best) continue;
      const Vec3 p = o + tt * d;
      if (p.x() * p.x() + p.y() * p.y() > r * r) continue;
      best = tt;
      bn = Vec3(0, 0, zc > 0 ? 1 : -1);
    }
  }
  if (!std::isfinite(best)) return false;
  *t = best;
  *n = bn;
  return true;
}

bool HitSphere(const Vec3& o, const Vec3& d, double r, double* t, Vec3* n) {
  const double a = d.squaredNorm(), b = 2 * o.dot(d), c = o.squaredNorm() - r * r;
  const double disc = b * b - 4 * a * c;
  if (disc < 0) return false;
  const double s = std::sqrt(disc);
  double tt = (-b - s) / (2 * a);
  if (tt <= 1e-9) tt = (-b + s) / (2 * a);
  if (tt <= 1e-9) return false;
  *t = tt;
  *n = (o + tt * d).normalized();
  return true;
}

struct Prim {
  SynthObject obj;
  Iso3 X_OW;
  geometry::Rgb color;
};

}  // namespace

std::vector<SynthObject> SynthSceneObjects(const std::string& name) {
  SWEEP_THROW_UNLESS(name == "plant", "unknown synthetic scene '{}' (known: plant)", name);
  std::vector<SynthObject> o;
  auto add = [&](std::string n, std::string type, Iso3 X, Vec3 dims, std::string group) {
    o.push_back({std::move(n), std::move(type), X, dims, std::move(group)});
  };
  // Floor: the top face of a slab at z = 0.
  add("floor", "box", At({0, 1.0, -0.05}), {4.0, 3.4, 0.1}, "floor");
  // Wall of three coplanar panels (front faces at y = 2.0) with 10 cm gaps between them.
  for (int k = 0; k < 3; ++k)
    add("wall_panel_" + std::to_string(k), "box", At({-1.1 + 1.1 * k, 2.02, 0.95}), {1.0, 0.04, 1.8}, "wall");
  // Vertical pipe with a hand-wheel valve facing the robot.
  add("pipe_vertical", "cylinder", At({-0.7, 1.3, 0.8}), {0.08, 0.08, 1.6}, "pipe_vertical");
  add("valve_stem", "cylinder", At({-0.7, 1.3 - 0.08 - 0.05 + 0.01, 0.9}, AxisY()), {0.02, 0.02, 0.1}, "pipe_vertical");
  add("valve_wheel", "cylinder", At({-0.7, 1.3 - 0.08 - 0.1 - 0.01, 0.9}, AxisY()), {0.12, 0.12, 0.03}, "pipe_vertical");
  // Horizontal pipe in front of the wall.
  add("pipe_horizontal", "cylinder", At({0.35, 1.75, 1.3}, AxisX()), {0.06, 0.06, 1.2}, "pipe_horizontal");
  // Tank: a vertical cylinder with a hemispherical top.
  add("tank_body", "cylinder", At({0.75, 1.1, 0.4}), {0.3, 0.3, 0.8}, "tank");
  add("tank_cap", "sphere", At({0.75, 1.1, 0.8}), {0.3, 0.3, 0.3}, "tank");
  // A box on the floor, turned by 25 degrees.
  add("box", "box", At({-0.05, 1.0, 0.175}, RotZ(25 * M_PI / 180)), {0.35, 0.35, 0.35}, "box");
  return o;
}

SynthResult SynthScene(const SynthOptions& opt) {
  SWEEP_THROW_UNLESS(!opt.out_dir.empty(), "synth-scene: --out must name a directory");
  SWEEP_THROW_UNLESS(std::isfinite(opt.noise_sigma_m) && opt.noise_sigma_m >= 0 && opt.noise_sigma_m < 0.1,
                     "synth-scene: noise sigma must be in [0, 0.1) m, got {}", opt.noise_sigma_m);
  SWEEP_THROW_UNLESS(opt.width >= 16 && opt.height >= 12 && opt.width <= 4096 && opt.height <= 4096,
                     "synth-scene: image size {}x{} out of range", opt.width, opt.height);
  SWEEP_THROW_UNLESS(opt.views >= 1 && opt.views <= 200, "synth-scene: views must be in [1, 200], got {}", opt.views);
  SynthResult result;
  result.objects = SynthSceneObjects(opt.name);
  std::error_code ec;
  fs::create_directories(fs::path(opt.out_dir) / "depth", ec);
  if (opt.color) fs::create_directories(fs::path(opt.out_dir) / "color", ec);
  SWEEP_THROW_UNLESS(fs::is_directory(fs::path(opt.out_dir) / "depth"), "synth-scene: cannot create '{}'",
                     opt.out_dir);

  const std::map<std::string, geometry::Rgb> palette = {{"floor", {120, 120, 110}}, {"wall", {200, 190, 170}},
                                                        {"pipe_vertical", {200, 60, 40}}, {"pipe_horizontal", {60, 110, 200}},
                                                        {"tank", {180, 180, 190}}, {"box", {190, 140, 60}}};
  std::vector<Prim> prims;
  for (const SynthObject& o : result.objects) prims.push_back({o, o.X_WO.inverse(), palette.at(o.group)});

  // Kinect-like pinhole scaled to the image size (fx = 0.82 width: 63 degree field of view).
  const double fx = 0.8125 * opt.width, fy = fx, cx = 0.5 * opt.width - 0.5, cy = 0.5 * opt.height - 0.5;
  std::mt19937_64 rng(opt.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::ofstream frames((fs::path(opt.out_dir) / "frames.txt").string());
  SWEEP_THROW_UNLESS(frames.good(), "synth-scene: cannot write '{}/frames.txt'", opt.out_dir);
  frames << "# synthetic scene '" << opt.name << "': DEPTH_PNG COLOR_PNG tx ty tz qx qy qz qw (camera-to-world)\n";
  for (int i = 0; i < opt.views; ++i) {
    // Viewpoints of a wrist camera around one base position: yaw sweep, two pitch levels.
    const double s = opt.views > 1 ? static_cast<double>(i) / (opt.views - 1) : 0.5;
    // Two levels: a high view looking down at the floor and the objects' tops, a lower one
    // looking ahead (so the horizontal pipe at 1.3 m and the wall's top are seen too).
    const double yaw = (-42 + 84 * s) * M_PI / 180, pitch = (i % 2 ? 42.0 : 12.0) * M_PI / 180;
    const Vec3 eye(0.25 * std::sin(yaw), 0.25 * std::cos(yaw) - 0.1, i % 2 ? 1.35 : 1.2);
    const Vec3 f(std::sin(yaw) * std::cos(pitch), std::cos(yaw) * std::cos(pitch), -std::sin(pitch));
    const Vec3 x = f.cross(Vec3::UnitZ()).normalized(), y = f.cross(x);
    Eigen::Matrix3d R_WC;
    R_WC.col(0) = x;
    R_WC.col(1) = y;
    R_WC.col(2) = f;
    geometry::DepthImage depth{opt.width, opt.height, std::vector<std::uint16_t>(static_cast<std::size_t>(opt.width) * opt.height, 0)};
    geometry::ColorImage color{opt.width, opt.height, std::vector<geometry::Rgb>(depth.data.size(), geometry::Rgb{0, 0, 0})};
    for (int v = 0; v < opt.height; ++v)
      for (int u = 0; u < opt.width; ++u) {
        const Vec3 d_W = R_WC * Vec3((u - cx) / fx, (v - cy) / fy, 1.0);  // unit camera-z: t is the depth
        double best = std::numeric_limits<double>::infinity();
        Vec3 best_n;
        const Prim* hit = nullptr;
        for (const Prim& p : prims) {
          const Vec3 o = p.X_OW * eye, d = p.X_OW.linear() * d_W;
          double t;
          Vec3 n;
          bool ok = false;
          if (p.obj.type == "box") ok = HitBox(o, d, 0.5 * p.obj.dimensions, &t, &n);
          else if (p.obj.type == "cylinder") ok = HitCylinder(o, d, p.obj.dimensions.x(), 0.5 * p.obj.dimensions.z(), &t, &n);
          else if (p.obj.type == "sphere") ok = HitSphere(o, d, p.obj.dimensions.x(), &t, &n);
          if (ok && t < best) {
            best = t;
            best_n = p.obj.X_WO.linear() * n;
            hit = &p;
          }
        }
        if (!hit) continue;
        double z = best;
        if (opt.noise_sigma_m > 0) z += opt.noise_sigma_m * z * z * gauss(rng);
        const double q = std::round(z * kDepthScale);
        if (z <= 0 || q >= 65535) continue;
        const std::size_t pix = static_cast<std::size_t>(v) * opt.width + u;
        depth.data[pix] = static_cast<std::uint16_t>(q);
        const double shade = 0.35 + 0.65 * std::abs(best_n.dot(d_W.normalized()));
        for (int k = 0; k < 3; ++k) color.data[pix][k] = static_cast<std::uint8_t>(std::lround(hit->color[k] * shade));
      }
    char name[32];
    std::snprintf(name, sizeof(name), "%03d.png", i);
    geometry::SaveDepthPng((fs::path(opt.out_dir) / "depth" / name).string(), depth);
    if (opt.color) geometry::SaveColorPng((fs::path(opt.out_dir) / "color" / name).string(), color);
    const geometry::Quat q(R_WC);
    frames << fmt::format("depth/{} {} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f}\n", name,
                          opt.color ? std::string("color/") + name : std::string("-"), eye.x(), eye.y(), eye.z(), q.x(),
                          q.y(), q.z(), q.w());
  }
  frames.close();
  SWEEP_THROW_UNLESS(frames.good(), "synth-scene: failed writing '{}/frames.txt'", opt.out_dir);
  result.frames = opt.views;

  nlohmann::json intr = {{"width", opt.width}, {"height", opt.height}, {"fx", fx}, {"fy", fy},
                         {"cx", cx}, {"cy", cy}, {"depth_scale", kDepthScale}};
  std::ofstream(fs::path(opt.out_dir) / "intrinsics.json") << intr.dump(2) << "\n";
  nlohmann::json objs = nlohmann::json::array();
  for (const SynthObject& o : result.objects) {
    const geometry::Quat q(o.X_WO.linear());
    const Vec3 p = o.X_WO.translation();
    objs.push_back({{"name", o.name}, {"type", o.type}, {"group", o.group},
                    {"position", {p.x(), p.y(), p.z()}}, {"quaternion", {q.x(), q.y(), q.z(), q.w()}},
                    {"dimensions", {o.dimensions.x(), o.dimensions.y(), o.dimensions.z()}}});
  }
  nlohmann::json truth = {
      {"format", "sweep.scene_truth.v1"},
      {"scene", opt.name},
      {"noise_sigma", opt.noise_sigma_m},
      {"seed", opt.seed},
      {"frames", opt.views},
      {"objects", objs},
      {"planes", {{{"name", "floor"}, {"normal", {0, 0, 1}}, {"offset", 0.0}},
                  {{"name", "wall"}, {"normal", {0, -1, 0}}, {"offset", 2.0}}}},
      {"notes", "box dimensions are full sizes; cylinder dimensions are radius, radius, length along its local z; "
                "sphere: radius x3; pose: position + quaternion (x y z w) of the object frame in world"}};
  std::ofstream tf(fs::path(opt.out_dir) / "scene_truth.json");
  tf << truth.dump(2) << "\n";
  SWEEP_THROW_UNLESS(tf.good(), "synth-scene: failed writing '{}/scene_truth.json'", opt.out_dir);
  return result;
}

}  // namespace sweep::perception
