# generator tests: one <unit>_test.cpp per unit.
fmp_add_test(objects_test SOURCES objects_test.cpp LIBS fmp::generator)
fmp_add_test(generate_test SOURCES generate_test.cpp LIBS fmp::generator)
fmp_add_test(scene_io_test SOURCES scene_io_test.cpp LIBS fmp::generator)
fmp_add_test(point_cloud_test SOURCES point_cloud_test.cpp LIBS fmp::generator)
fmp_add_test(spec_validator_test SOURCES spec_validator_test.cpp LIBS fmp::generator)
fmp_add_test(sphere_agreement_test SOURCES sphere_agreement_test.cpp LIBS fmp::generator)
fmp_add_test(moveit_yaml_test SOURCES moveit_yaml_test.cpp LIBS fmp::generator)
