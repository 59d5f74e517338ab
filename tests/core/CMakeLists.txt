# core tests: kinematics, robot loading, collision world, self-collision sampling.
fmp_add_test(kinematics_test SOURCES kinematics_test.cpp LIBS fmp::core)
fmp_add_test(robot_model_test SOURCES robot_model_test.cpp LIBS fmp::core)
fmp_add_test(collision_world_test SOURCES collision_world_test.cpp LIBS fmp::core Threads::Threads)
fmp_add_test(self_collision_test SOURCES self_collision_test.cpp LIBS fmp::core)
fmp_add_test(ik_test SOURCES ik_test.cpp LIBS fmp::core)
fmp_add_test(sphere_checker_test SOURCES sphere_checker_test.cpp LIBS fmp::core)
fmp_add_test(job_runner_test SOURCES job_runner_test.cpp LIBS fmp::core Threads::Threads)
fmp_add_test(convex_decomposition_test SOURCES convex_decomposition_test.cpp LIBS fmp::core)
