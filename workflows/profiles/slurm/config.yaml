# Snakemake 7 profile: every job of workflows/Snakefile becomes a Slurm job (sbatch), with the
# memory and time limits the Snakefile computes per rule and mesh (resources mem_mb and runtime,
# from the input's vertex count; workflows/scripts/meshsal_workflow.py, MEMORY and SECONDS).
# Use (from the repository, on a login node of a cluster whose nodes share the file system):
#   snakemake -s workflows/Snakefile --profile workflows/profiles/slurm \
#       --config input=DATASET output=RESULTS bin=$PWD/build/apps
# Site settings (partition, account, QOS) go in the sbatch line below, e.g. --partition=short.
# Test without a cluster: add --dry-run (tests/workflow runs it, and the same profile against a
# fake sbatch/sacct that runs the jobs locally).

cluster: >-
  mkdir -p slurm &&
  sbatch --parsable
  --job-name=meshsal-{rule}
  --cpus-per-task={threads}
  --mem={resources.mem_mb}
  --time={resources.runtime}
  --output=slurm/{rule}-%j.log
# A job's state from sacct: success, failed (also out of memory or time: Snakemake then retries it,
# restart-times below, with twice the memory and time) or running (also while sacct has no record).
cluster-status: >-
  bash -c 'case "$(sacct -j "${1%%;*}" -X -n -P -o State 2>/dev/null | head -n 1 | cut -d " " -f 1)" in
  COMPLETED) echo success;; PENDING|RUNNING|REQUEUED|RESIZING|SUSPENDED|CONFIGURING|COMPLETING|"") echo running;;
  *) echo failed;; esac' meshsal-status
cluster-cancel: scancel
jobs: 200                      # at most this many Slurm jobs queued or running at once
max-jobs-per-second: 10
max-status-checks-per-second: 2
latency-wait: 60               # shared file systems show a job's outputs late
restart-times: 1               # a second attempt with attempt=2: twice the memory and time
keep-going: true               # a bad mesh does not stop the others (summary.csv marks it)
rerun-incomplete: true
printshellcmds: true
# a stage's options (params), its input set and the rule's code changing rerun it and what follows
rerun-triggers: [mtime, params, input, code]
# threads per job (-j of the executables; results do not depend on it): describe is the one that
# uses more than a core for long
set-threads: [describe=2, segment=2]
default-resources: [mem_mb=1000, runtime=30]
