#pragma once
// The JSON helpers of contracts (contracts/json.h) under their planner names, for the formats
// planner still holds (the mission, path, scene and perception documents; issue 17 moves them
// beside their types in contracts, as sweep.trajectory.v1 already is).

#include "sweep/contracts/json.h"

namespace sweep::planner {

using contracts::Dump;
using contracts::HasFormat;
using contracts::IntField;
using contracts::Json;
using contracts::LiftsFromJson;
using contracts::LoadJsonFile;
using contracts::Member;
using contracts::NumberField;
using contracts::ParseJson;
using contracts::StringField;
using contracts::ToJson;
using contracts::Vec3FromJson;

}  // namespace sweep::planner
