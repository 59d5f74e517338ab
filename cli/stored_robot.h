// The robot a command works with: --urdf when given, else the robot its database records.
#pragma once

#include <optional>
#include <string>

#include "fmp/core/robot_model.h"
#include "fmp/db/database.h"
#include "fmp/generator/scene_store.h"

namespace fmp::cli {

/// `urdf` when not empty (an override: the commands check its hash against the rows'); else
/// the one robot the problems of `db_path` (of suite `suite_id`, when given) were made for, as
/// stored with them; else fmp's own UR5e (a database without robots rows).
inline RobotModel robotFor(const std::string& urdf, const std::string& db_path,
                           std::optional<int64_t> suite_id = std::nullopt,
                           LinkMeshMode link_meshes = LinkMeshMode::Pieces) {
  RobotLoadOptions load;
  load.link_meshes = link_meshes;
  if (!urdf.empty()) return RobotModel::fromUrdfFile(urdf, load);
  db::Database db = db::Database::open(db_path, db::OpenMode::ReadOnly);
  if (const std::optional<int64_t> id = generator::soleRobotId(db, suite_id)) {
    return generator::loadStoredRobot(db, *id, link_meshes);
  }
  return RobotModel::fromUrdfFile(FMP_DEFAULT_URDF, load);
}

}  // namespace fmp::cli
