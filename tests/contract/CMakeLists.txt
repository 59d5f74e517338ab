# The CollisionChecker contract, one typed suite over every implementation (Bullet, spheres,
# screened), Bullet on the same scene as the reference.
fmp_add_test(checker_contract_test SOURCES checker_contract_test.cpp LIBS fmp::core)
