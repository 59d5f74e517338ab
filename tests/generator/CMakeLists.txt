# generator tests: one <unit>_test.cpp per unit.
