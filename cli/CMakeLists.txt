# The thin `fmp` command: parses arguments and dispatches to the stage libraries.
add_executable(fmp main.cpp robot_commands.cpp db_commands.cpp spec_commands.cpp scene_commands.cpp
                   generate_commands.cpp expert_commands.cpp policy_commands.cpp eval_commands.cpp
                   view_commands.cpp robot_name.cpp)
target_link_libraries(fmp PRIVATE fmp::core fmp::db fmp::generator fmp::expert fmp::policy
                                  fmp::evaluator CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(fmp PRIVATE
  FMP_DEFAULT_URDF="${PROJECT_SOURCE_DIR}/robots/ur5e/ur5e.urdf")
fmp_apply_common(fmp)
