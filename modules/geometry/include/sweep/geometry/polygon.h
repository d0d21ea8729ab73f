#pragma once
// Planar polygons with holes: the JSON surface format of docs/formats.md#surface-input, validation,
// 2D predicates and triangulation.

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "sweep/geometry/types.h"

namespace sweep::geometry {

/// An orthonormal frame of a plane: p = origin + x u + y v; n = u x v.
struct PlaneFrame {
  Vec3 origin = Vec3::Zero();
  Vec3 u = Vec3::UnitX();
  Vec3 v = Vec3::UnitY();
  Vec3 n = Vec3::UnitZ();
  Vec2 To2(const Vec3& p) const { return {(p - origin).dot(u), (p - origin).dot(v)}; }
  Vec3 To3(const Vec2& q) const { return origin + q.x() * u + q.y() * v; }
};

/// Least-squares plane of `points` (>= 3); the normal follows the Newell normal of the ring
/// order when `ring` is true (right-hand rule), else the smallest principal axis.
PlaneFrame FitPlane(const std::vector<Vec3>& points, bool ring);

/// Parses `{"polygon": [[x,y,z], ...], "holes": [[[x,y,z], ...], ...]}` ("holes" optional).
/// `where` names the source in errors. Does not validate the geometry (see ValidatePolygon3).
Polygon3 Polygon3FromJson(const nlohmann::json& j, const std::string& where);
/// Reads and parses a polygon JSON file; errors name the file.
Polygon3 LoadPolygonJson(const std::string& path);
nlohmann::json ToJson(const Polygon3& polygon);

/// Validation of a 3D polygon with holes. Throws sweep::Error (kInvalidArgument) naming what is
/// wrong and where: fewer than 3 vertices in a ring, non-finite coordinates, a vertex farther
/// than `planarity_tolerance_m` from the best plane (<= 0: 1e-3 of the outer diameter),
/// repeated consecutive vertices, self-intersection (within or between rings), a hole not
/// inside the outer boundary or inside another hole, zero or negative net area.
/// Returns the polygon's plane frame (normal by the right-hand rule of the outer ring).
PlaneFrame ValidatePolygon3(const Polygon3& polygon, const std::string& what, double planarity_tolerance_m = -1);

/// The same 2D checks for a plane polygon (all but planarity).
void ValidatePolygon2(const Polygon2& polygon, const std::string& what);

/// Signed area of a ring (> 0 counter-clockwise).
double SignedArea(const std::vector<Vec2>& ring);
/// Area of outer minus holes.
double Area(const Polygon2& polygon);
/// Even-odd point-in-ring test.
bool InsideRing(const std::vector<Vec2>& ring, const Vec2& p);
/// Inside the outer ring and not inside any hole.
bool Inside(const Polygon2& polygon, const Vec2& p);
/// Closest point on the polygon boundary (outer and holes) to p; `distance` gets |p - q|.
Vec2 ClosestBoundaryPoint(const Polygon2& polygon, const Vec2& p, double* distance = nullptr);
/// True if closed segments ab and cd intersect (touching counts).
bool SegmentsIntersect(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d);
/// True if the open segment ab lies inside the polygon: it crosses no boundary edge properly
/// and its midpoint is inside.
bool SegmentInside(const Polygon2& polygon, const Vec2& a, const Vec2& b);
/// The polygon with outer counter-clockwise and holes clockwise.
Polygon2 Normalized(const Polygon2& polygon);

/// Triangulates a simple polygon with holes by ear clipping after bridging each hole to the
/// outer ring (Eberly, "Triangulation by Ear Clipping", 2008). Returns faces indexing the
/// concatenation outer, holes[0], holes[1], ... (counter-clockwise). The polygon must be valid.
std::vector<std::array<int, 3>> TriangulatePolygon2(const Polygon2& polygon);

/// Validates and triangulates a 3D polygon; the mesh's normal follows the outer ring's
/// right-hand rule. Throws like ValidatePolygon3.
TriangleMesh TriangulatePolygon3(const Polygon3& polygon, const std::string& what);

}  // namespace sweep::geometry
