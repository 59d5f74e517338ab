# expert tests: planners, optimiser, verification, batch jobs (including a kill -9 resume).
fmp_add_test(expert_test SOURCES expert_test.cpp LIBS fmp::expert)
