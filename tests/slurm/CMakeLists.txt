# Slurm local-cluster test (label slow;slurm), filled in by the Slurm issue.
