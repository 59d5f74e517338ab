# fmp::policy — the Flow Motion Policy in LibTorch: dataset reader, model, trainer, sampler.
# The only stage that includes Torch; its public headers are Torch-free.
find_package(Torch REQUIRED CONFIG)
find_package(ZLIB REQUIRED)  # zip_check.cpp: CRC-32 and inflate of the model file

# Torch-free parts compile fast; the Torch translation units (model, train, policy) ~45 s each.
fmp_stage_library(policy SOURCES src/augment.cpp src/config.cpp src/point_sets.cpp src/data.cpp src/training_data.cpp src/model.cpp src/model_file.cpp src/model_path.cpp src/zip_check.cpp
                                 src/heads.cpp
                                 src/train.cpp src/policy.cpp)
target_link_libraries(fmp_policy PUBLIC fmp::core nlohmann_json::nlohmann_json
                                 PRIVATE fmp::db fmp::generator ${TORCH_LIBRARIES} spdlog::spdlog ZLIB::ZLIB)
target_include_directories(fmp_policy SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
target_include_directories(fmp_policy PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
