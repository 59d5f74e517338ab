# Slurm local-cluster test: a real single-node Slurm (munged, slurmctld, slurmd) runs a tiny dataset
# job through scripts/slurm/ (4 array tasks x 2 scenes x 3 problems, one expert task cancelled and
# requeued) and the merged dataset is checked. Label slow;slurm: `ctest -LE slow` skips it,
# `ctest -L slurm` (scripts/test.sh --slurm) runs it. Needs root; exit 77 = skipped.
find_program(FMP_BASH bash REQUIRED)
add_test(NAME slurm_local_cluster
         COMMAND ${FMP_BASH} ${PROJECT_SOURCE_DIR}/scripts/slurm/local_cluster.sh
                 --fmp $<TARGET_FILE:fmp> --tasks 4 --scenes 2 --problems 3 --timeout 840)
set_tests_properties(slurm_local_cluster PROPERTIES
  LABELS "slow;slurm"
  TIMEOUT 900
  SKIP_RETURN_CODE 77
  RUN_SERIAL TRUE)
