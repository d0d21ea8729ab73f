#pragma once
// The JSON of the formats in docs/formats.md (sweep.*.v1): reading fields with errors that name
// the field (and the file), writing Eigen vectors as arrays. The readers and writers of each
// format use these; planner re-exports them for the formats it still holds.

#include <nlohmann/json.hpp>

#include <string>
#include <string_view>
#include <vector>

#include "sweep/geometry/types.h"

namespace sweep::contracts {

using Json = nlohmann::json;

/// Parses a JSON file; throws sweep::Error naming the file and the parse position.
Json LoadJsonFile(const std::string& path);
/// Parses JSON text; `what` names the source in errors.
Json ParseJson(std::string_view text, std::string_view what);

Json ToJson(const geometry::Vec3& v);
/// Reads a 3-array of finite numbers at `field` ("surfaces[2].polygon[0]" in errors).
geometry::Vec3 Vec3FromJson(const Json& j, std::string_view field);
/// Required number field of an object, finite; throws naming `where.key`.
double NumberField(const Json& obj, std::string_view key, std::string_view where);
/// Optional number field with a default.
double NumberField(const Json& obj, std::string_view key, std::string_view where, double dflt);
/// Required integer field in [lo, hi] (a fraction, NaN, or a number out of range is refused
/// naming `where.key` and the range: no silent wrap of 3.4e9 into an int).
long long IntField(const Json& obj, std::string_view key, std::string_view where, long long lo, long long hi);
/// Optional integer field with a default.
long long IntField(const Json& obj, std::string_view key, std::string_view where, long long lo, long long hi,
                   long long dflt);
std::string StringField(const Json& obj, std::string_view key, std::string_view where);
/// The optional "lifts" of a sweep.path.v1 document with `waypoints` waypoints: strictly
/// increasing integers in [1, waypoints) (empty when absent); throws naming `where.lifts[i]`.
std::vector<std::size_t> LiftsFromJson(const Json& path, std::size_t waypoints, std::string_view where);
/// The member `key` of `obj`, or null when `obj` is no object or lacks it (never throws).
const Json& Member(const Json& obj, std::string_view key);
/// True when `obj` is an object whose "format" is the string `format`.
bool HasFormat(const Json& obj, std::string_view format);

/// One-line compact dump (for --json) or indented (human files).
std::string Dump(const Json& j, bool pretty = false);

}  // namespace sweep::contracts
