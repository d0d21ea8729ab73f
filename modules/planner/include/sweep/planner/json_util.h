#pragma once
// Small helpers for the JSON formats of CONTRACTS.md: reading fields with errors that name
// the field (and the file), writing Eigen vectors as arrays.

#include <nlohmann/json.hpp>

#include <string>
#include <string_view>

#include "sweep/geometry/types.h"

namespace sweep::planner {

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
std::string StringField(const Json& obj, std::string_view key, std::string_view where);

/// One-line compact dump (for --json) or indented (human files).
std::string Dump(const Json& j, bool pretty = false);

}  // namespace sweep::planner
