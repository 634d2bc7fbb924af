#!/usr/bin/env bash
# A calibration on a Slurm cluster: 12 ranks of one core each, one per triaxial run of an
# evaluation of the Table 2 twin (6 conditions x 2 packings). Submit from the repository root:
#
#   sbatch scripts/slurm/calibrate.sbatch experiments/table2/twin_table2.json out/twin
#
# The output folder must be on a file system every node sees. If the job is killed (time limit,
# node failure), submit the same line again: the calibration resumes from its journal.
#SBATCH --job-name=triaxcal
#SBATCH --ntasks=12
#SBATCH --cpus-per-task=1
#SBATCH --time=02:00:00
#SBATCH --output=triaxcal-%j.log
set -euo pipefail
job=${1:?usage: sbatch calibrate.sbatch JOB.json OUT_DIR}
out=${2:?usage: sbatch calibrate.sbatch JOB.json OUT_DIR}
export OMP_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
export OMP_WAIT_POLICY=PASSIVE
# srun starts the ranks (PMI/PMIx); `mpirun -np "$SLURM_NTASKS"` works as well with Open MPI.
# A run still going after an hour is stopped and counted as failed rather than holding the job.
srun build/triaxcal calibrate "$job" --out "$out" --threads "$OMP_NUM_THREADS" --run-timeout 3600
