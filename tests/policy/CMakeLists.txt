# policy tests: flow matching on a toy distribution, attention gradients, point sets, dataset,
# overfitting a handful of expert trajectories, save/load and exact resume.
find_package(Torch REQUIRED CONFIG)
fmp_add_test(policy_test SOURCES policy_test.cpp LIBS fmp::policy fmp::evaluator fmp::generator fmp::expert fmp::db ${TORCH_LIBRARIES})
target_include_directories(policy_test SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
target_include_directories(policy_test PRIVATE ${PROJECT_SOURCE_DIR}/policy/src ${PROJECT_SOURCE_DIR}/tests)
# Torch-free: the yaw symmetry's conditions and exactness.
fmp_add_test(augment_test SOURCES augment_test.cpp LIBS fmp::policy fmp::db)
target_include_directories(augment_test PRIVATE ${PROJECT_SOURCE_DIR}/policy/src ${PROJECT_SOURCE_DIR}/tests)
# The ablation heads (diffusion, gmm, regression; U-Net, transformer, DiT networks).
fmp_add_test(heads_test SOURCES heads_test.cpp LIBS fmp::policy fmp::db ${TORCH_LIBRARIES})
target_include_directories(heads_test SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
target_include_directories(heads_test PRIVATE ${PROJECT_SOURCE_DIR}/policy/src ${PROJECT_SOURCE_DIR}/tests)
# Torch-free: the model file's zip check.
fmp_add_test(zip_check_test SOURCES zip_check_test.cpp LIBS fmp::policy)
target_include_directories(zip_check_test PRIVATE ${PROJECT_SOURCE_DIR}/policy/src)
