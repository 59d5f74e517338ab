// `fmp scene export`, `fmp export moveit|ompl-benchmark` and `fmp import mesh|moveit`: scenes and
// results out to other tools, MoveIt and meshes in.
#include <Eigen/Geometry>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "commands.h"
#include "fmp/core/error.h"
#include "fmp/core/hash.h"
#include "fmp/core/log.h"
#include "fmp/core/robot_model.h"
#include "fmp/db/database.h"
#include "fmp/evaluator/ompl_benchmark.h"
#include "fmp/generator/scene_io.h"
#include "fmp/generator/scene_store.h"
#include "parse.h"
#include "stored_robot.h"

namespace fmp::cli {
namespace {

struct ExportArgs {
  std::string db, out, format, with_robot, urdf{FMP_DEFAULT_URDF};
  int64_t scene{0};
  int64_t problem{0};
  bool no_points{false};
};

int sceneExport(const ExportArgs& args) {
  const generator::ExportFormat format = [&] {
    if (!args.format.empty()) return generator::exportFormatFromName(args.format);
    const std::string ext = std::filesystem::path(args.out).extension().string();
    if (ext.empty())
      throw Error("--out " + args.out + ": no extension; give --format gltf|glb|obj|ply");
    try {
      return generator::exportFormatFromName(ext.substr(1));
    } catch (const Error&) {
      throw Error("--out " + args.out + ": cannot tell the format from '" + ext +
                  "'; give --format gltf|glb|obj|ply");
    }
  }();
  db::Database db = db::Database::open(args.db, db::OpenMode::ReadOnly);
  const generator::Scene scene = generator::loadScene(db, args.scene);
  std::optional<RobotModel> robot;
  Eigen::VectorXd q;
  if (!args.with_robot.empty()) {
    int64_t problem_id = args.problem;
    if (problem_id == 0) {
      db::Statement first =
          db.prepare("SELECT id FROM problems WHERE scene_id = ?1 ORDER BY id LIMIT 1");
      first.bind(1, args.scene);
      if (!first.step()) {
        throw Error(args.db + ": scene " + std::to_string(args.scene) +
                    " has no problems, so --with-robot has no configuration to show");
      }
      problem_id = first.columnInt64(0);
    }
    const generator::Problem problem = generator::loadProblem(db, problem_id);
    if (problem.scene_id != args.scene) {
      throw Error("--problem " + std::to_string(problem_id) + ": belongs to scene " +
                  std::to_string(problem.scene_id) + ", not scene " + std::to_string(args.scene));
    }
    robot = RobotModel::fromUrdfFile(args.urdf);
    db::Statement row = db.prepare("SELECT urdf_hash, name, dof FROM robots WHERE id = ?1");
    row.bind(1, problem.robot_id);
    if (row.step()) {
      if (row.columnText(0) != contentHash(robot->urdfText())) {
        spdlog::warn(
            "{}: differs from the URDF of robots row {} ('{}', hash {}); showing it anyway",
            args.urdf, problem.robot_id, row.columnText(1), row.columnText(0));
      }
      if (row.columnInt64(2) != robot->dof()) {
        throw Error("--urdf " + args.urdf + ": robot has " + std::to_string(robot->dof()) +
                    " joints but problem " + std::to_string(problem_id) + " was made for " +
                    std::to_string(row.columnInt64(2)));
      }
    }
    q = args.with_robot == "start" ? problem.start : problem.goal;
    std::cout << "robot " << robot->name() << " at the " << args.with_robot << " of problem "
              << problem_id << "\n";
  }
  generator::exportScene(scene, args.out, format, robot ? &*robot : nullptr, robot ? &q : nullptr,
                         !args.no_points);
  std::cout << "wrote " << args.out << " (" << generator::exportFormatName(format) << ", scene "
            << args.scene << ", " << scene.obstacles.size() << " obstacles"
            << (args.no_points ? "" : ", " + std::to_string(scene.points.size()) + " points")
            << ")\n";
  return 0;
}

struct ImportArgs {
  std::string db, mesh, scene_yaml, request_yaml, dir, robot, xyz{"0,0,0"}, rpy{"0,0,0"},
      scale{"1"};
  std::string invalid{"keep"}, link_meshes{"pieces"};
  bool family_given{false};
  generator::ImportOptions options;
};

void addImportOptions(CLI::App* cmd, ImportArgs& args) {
  cmd->add_option("--db", args.db, "Database file (created if missing)")->required();
  cmd->add_option("--family", args.options.family, "Scene family of the rows")
      ->capture_default_str();
  cmd->add_option("--split", args.options.split, "train | val | heldout")
      ->check(CLI::IsMember({"train", "val", "heldout"}))
      ->capture_default_str();
  cmd->add_option("--points", args.options.points, "Surface points sampled for the point cloud")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--seed", args.options.seed, "Seed of the point sampling")->capture_default_str();
}

int importMeshCommand(const ImportArgs& args) {
  const std::vector<double> xyz = parseNumbers("--xyz", args.xyz, 3);
  const std::vector<double> rpy = parseNumbers("--rpy", args.rpy, 3);
  Eigen::Vector3d scale;
  if (args.scale.find(',') == std::string::npos) {
    scale.setConstant(parseNumbers("--scale", args.scale, 1)[0]);
  } else {
    const std::vector<double> s = parseNumbers("--scale", args.scale, 3);
    scale = Eigen::Vector3d(s[0], s[1], s[2]);
  }
  // URDF convention: fixed-axis roll, pitch, yaw (R = Rz(yaw) Ry(pitch) Rx(roll)).
  Eigen::Isometry3d base_T_mesh = Eigen::Isometry3d::Identity();
  base_T_mesh.translation() = Eigen::Vector3d(xyz[0], xyz[1], xyz[2]);
  base_T_mesh.linear() = (Eigen::AngleAxisd(rpy[2], Eigen::Vector3d::UnitZ()) *
                          Eigen::AngleAxisd(rpy[1], Eigen::Vector3d::UnitY()) *
                          Eigen::AngleAxisd(rpy[0], Eigen::Vector3d::UnitX()))
                             .toRotationMatrix();
  std::optional<RobotModel> robot;
  if (!args.robot.empty()) robot = RobotModel::fromUrdfFile(args.robot);
  db::Database db = db::Database::open(args.db);
  const int64_t scene_id = generator::importMesh(db, args.mesh, base_T_mesh, scale,
                                                 robot ? &*robot : nullptr, args.options);
  db::Statement run = db.prepare("SELECT run_id FROM scenes WHERE id = ?1");
  run.bind(1, scene_id);
  run.step();
  std::cout << args.db << ": imported " << args.mesh << " as scene " << scene_id << " (run "
            << run.columnInt64(0) << ", family " << args.options.family << ", split "
            << args.options.split << ")\n";
  return 0;
}

/// `fmp import moveit --dir`: a whole MotionBenchMaker-layout set, with progress and counts.
int importMoveItSetCommand(const ImportArgs& args, const RobotModel& robot) {
  db::Database db = db::Database::open(args.db);
  generator::MoveItSetOptions o;
  o.import = args.options;
  o.family_given = args.family_given;
  o.invalid =
      args.invalid == "skip" ? generator::InvalidProblems::Skip : generator::InvalidProblems::Keep;
  ProgressClock clock;
  const generator::MoveItSetReport r =
      generator::importMoveItSet(db, args.dir, robot, o, [&](int done, int total) {
        if (clock.due(done, total))
          spdlog::info("{}/{} problems  {:.1f}/s  ETA {:.0f} s", done, total, clock.rate(),
                       clock.etaS());
      });
  for (const std::string& m : r.messages) spdlog::warn("{}", m);
  std::cout << args.db << ": " << r.pairs << " problems in " << args.dir << " (run " << r.run_id
            << ", " << r.seconds << " s, "
            << (r.seconds > 0 ? (r.pairs - r.already) / r.seconds : 0.0)
            << " problems/s): " << r.imported << " imported, " << r.already << " already there, "
            << r.invalid << " in collision ("
            << (o.invalid == generator::InvalidProblems::Skip ? "skipped" : "kept") << "), "
            << r.rejected << " rejected; link meshes as " << linkMeshModeName(robot.linkMeshMode())
            << "\n";
  return r.rejected > 0 ? 1 : 0;
}

int importMoveItCommand(const ImportArgs& args) {
  RobotLoadOptions load;
  load.link_meshes = linkMeshModeFromName(args.link_meshes);
  load.package_paths = args.options.package_paths;
  const RobotModel robot = RobotModel::fromUrdfFile(args.robot, load);
  if (!args.dir.empty()) return importMoveItSetCommand(args, robot);
  db::Database db = db::Database::open(args.db);
  const int64_t scene_id =
      generator::importMoveIt(db, args.scene_yaml, args.request_yaml, robot, args.options);
  db::Statement row = db.prepare(
      "SELECT s.run_id, json_array_length(s.obstacles_json), p.id, p.robot_id FROM scenes s "
      "LEFT JOIN problems p ON p.scene_id = s.id WHERE s.id = ?1");
  row.bind(1, scene_id);
  row.step();
  std::cout << args.db << ": imported " << args.scene_yaml << " as scene " << scene_id << " ("
            << row.columnInt64(1) << " obstacles, run " << row.columnInt64(0) << ")";
  if (!row.columnIsNull(2)) {
    std::cout << ", problem " << row.columnInt64(2) << " (robot " << row.columnInt64(3) << ") from "
              << args.request_yaml;
  }
  std::cout << "\n";
  return 0;
}

struct ExportMoveItArgs {
  std::string db, out, urdf;
  std::vector<int64_t> problems;
};

int exportMoveItCommand(const ExportMoveItArgs& args) {
  const RobotModel robot = robotFor(args.urdf, args.db);
  db::Database db = db::Database::open(args.db, db::OpenMode::ReadOnly);
  for (int64_t id : args.problems) {
    const generator::ExportedMoveIt files = generator::exportMoveIt(db, id, robot, args.out);
    std::cout << args.db << ": problem " << id << " -> " << files.scene_yaml << ", "
              << files.request_yaml << "\n";
  }
  return 0;
}

int exportOmplBenchmarkCommand(const evaluator::OmplBenchmarkSettings& settings) {
  const evaluator::OmplBenchmarkExport e = evaluator::exportOmplBenchmark(settings);
  std::cout << settings.results_path << " -> " << e.out_path << ": " << e.experiments.size()
            << " experiment(s), " << e.planner_configs << " planner config(s), " << e.runs
            << " run(s)\n";
  return 0;
}

}  // namespace

void addSceneCommands(CLI::App& app, Action& action) {
  CLI::App* scene = app.add_subcommand("scene", "Work with stored scenes");
  scene->require_subcommand(1);
  auto ex = std::make_shared<ExportArgs>();
  CLI::App* exp = scene->add_subcommand(
      "export", "Write a scene (mesh, point cloud, optionally the robot) as glTF, GLB, OBJ or PLY");
  exp->add_option("--db", ex->db, "Database file")->required()->check(CLI::ExistingFile);
  exp->add_option("--scene", ex->scene, "Scene id")->required();
  exp->add_option("--out", ex->out, "Output file")->required();
  exp->add_option("--format", ex->format,
                  "gltf | glb | obj | ply (default: from the --out extension)");
  auto* with_robot =
      exp->add_option("--with-robot", ex->with_robot,
                      "Add the robot's collision geometry at the problem's start or goal")
          ->check(CLI::IsMember({"start", "goal"}));
  exp->add_option("--problem", ex->problem,
                  "Problem id for --with-robot (default: the scene's first)")
      ->needs(with_robot);
  exp->add_option("--urdf", ex->urdf, "Robot URDF for --with-robot (default: fmp's own UR5e)");
  exp->add_flag("--no-points", ex->no_points, "Leave the point cloud out");
  exp->callback([&action, ex] { action = [ex] { return sceneExport(*ex); }; });

  CLI::App* import = app.add_subcommand("import", "Import scenes from mesh files or MoveIt YAML");
  import->require_subcommand(1);
  auto mesh = std::make_shared<ImportArgs>();
  CLI::App* m = import->add_subcommand(
      "mesh", "Import a mesh file (STL, OBJ, DAE, PLY, glTF...) as one obstacle");
  m->add_option("--mesh", mesh->mesh, "Mesh file")->required()->check(CLI::ExistingFile);
  addImportOptions(m, *mesh);
  m->add_option("--xyz", mesh->xyz, "Mesh frame position in the robot base frame, m (x,y,z)")
      ->capture_default_str();
  m->add_option("--rpy", mesh->rpy, "Mesh frame roll,pitch,yaw, rad (URDF convention)")
      ->capture_default_str();
  m->add_option("--scale", mesh->scale, "Scale factor s or sx,sy,sz applied to the file's units")
      ->capture_default_str();
  m->add_option("--robot", mesh->robot, "URDF of the robot the scene is for (adds its robots row)");
  m->callback([&action, mesh] { action = [mesh] { return importMeshCommand(*mesh); }; });

  CLI::App* export_cmd = app.add_subcommand("export", "Export problems to other tools' formats");
  export_cmd->require_subcommand(1);
  auto em = std::make_shared<ExportMoveItArgs>();
  CLI::App* emc =
      export_cmd->add_subcommand("moveit",
                                 "Write problems as moveit_msgs/PlanningScene + MotionPlanRequest "
                                 "YAML (sceneNNNN.yaml, requestNNNN.yaml)");
  emc->add_option("--db", em->db, "Database holding the problems")
      ->required()
      ->check(CLI::ExistingFile);
  emc->add_option("--problem", em->problems, "problems.id (repeatable)")->required();
  emc->add_option("--out", em->out, "Output folder (created; NNNN is the problem id)")->required();
  emc->add_option("--urdf", em->urdf, "Robot URDF (default: the robot the database stores)");
  emc->callback([&action, em] { action = [em] { return exportMoveItCommand(*em); }; });

  auto ob = std::make_shared<evaluator::OmplBenchmarkSettings>();
  CLI::App* obc = export_cmd->add_subcommand(
      "ompl-benchmark",
      "Write eval results as an OMPL benchmark database (the SQLite file "
      "ompl_benchmark_statistics.py writes and Planner Arena reads): one experiment per suite "
      "family, one planner config per eval run, one run per task");
  obc->add_option("--results", ob->results_path, "Results file of fmp eval")
      ->required()
      ->check(CLI::ExistingFile);
  obc->add_option("--out", ob->out_path,
                  "Benchmark database to write (written under a temporary name, then renamed; "
                  "an existing file is refused unless --force)")
      ->required();
  obc->add_flag("--force", ob->overwrite, "Replace an existing --out");
  obc->callback([&action, ob] { action = [ob] { return exportOmplBenchmarkCommand(*ob); }; });

  auto moveit = std::make_shared<ImportArgs>();
  moveit->robot = FMP_DEFAULT_URDF;
  CLI::App* mv =
      import->add_subcommand("moveit",
                             "Import a moveit_msgs/PlanningScene YAML (+ MotionPlanRequest), or a "
                             "whole MotionBenchMaker-layout set (--dir)");
  auto* scene_opt =
      mv->add_option("--scene", moveit->scene_yaml, "PlanningScene YAML")->check(CLI::ExistingFile);
  mv->add_option("--request", moveit->request_yaml, "MotionPlanRequest YAML: adds one problem")
      ->check(CLI::ExistingFile)
      ->needs(scene_opt);
  auto* dir_opt =
      mv->add_option(
            "--dir", moveit->dir,
            "A problem set: DIR/<family>/sceneNNNN.yaml + requestNNNN.yaml (family from the folder "
            "name), or the pairs flat in DIR (family: --family, else the folder's name); resumable")
          ->check(CLI::ExistingDirectory)
          ->excludes(scene_opt);
  mv->add_option("--invalid", moveit->invalid,
                 "--dir: a problem whose start or goal collides is kept (flagged in the "
                 "scene metadata) or skipped; either way it is named with the colliding pair")
      ->check(CLI::IsMember({"keep", "skip"}))
      ->capture_default_str();
  mv->add_option("--link-meshes", moveit->link_meshes,
                 "Robot link meshes: convex pieces where a mesh is concave (pieces), or one convex "
                 "hull per mesh (hull)")
      ->check(CLI::IsMember({"pieces", "hull"}))
      ->capture_default_str();
  mv->add_option("--robot", moveit->robot, "Robot URDF (default: fmp's own UR5e)");
  mv->add_option("--package-path", moveit->options.package_paths,
                 "Directory searched for package:// meshes of the robot and the scenes "
                 "(repeatable; then ROS_PACKAGE_PATH, AMENT_PREFIX_PATH)");
  addImportOptions(mv, *moveit);
  mv->callback([&action, moveit, mv, scene_opt, dir_opt] {
    if (scene_opt->count() == 0 && dir_opt->count() == 0)
      throw CLI::RequiredError("--scene or --dir");
    moveit->family_given = mv->get_option("--family")->count() > 0;
    action = [moveit] { return importMoveItCommand(*moveit); };
  });
}

}  // namespace fmp::cli
