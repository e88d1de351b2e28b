// The `slurm` backend's parts that need no cluster (docs/slurm.md): its
// options (`--backend-option KEY=VALUE`), the batch script one job becomes,
// and how the script's result file turns back into a JobResult. The backend
// itself (CreateSlurmBackend, backend.h) submits with sbatch and polls
// squeue, then sacct or scontrol.
#pragma once

#include <string>
#include <vector>

#include "simslam/suite/backend.h"

namespace simslam {

struct SlurmOptions {
  std::string partition;            // --partition; empty = the cluster's default
  std::string account;              // --account; empty = the user's default
  int cpus_per_task = 1;            // --cpus-per-task: one run is one process, mostly serial
  std::string mem;                  // --mem (e.g. "4G"); empty = the partition's default
  std::vector<std::string> sbatch;  // more #SBATCH arguments, one per `sbatch=...` option
  double poll_s = 2.0;              // seconds between squeue calls: gentle on a shared controller
  std::string tool_dir;             // folder of sbatch/squeue/...; empty = found on PATH
  bool IsValid(std::string* why) const;
};

// `extra` holds "key=value" items: partition, account, cpus, mem, sbatch
// (repeatable), poll, tool_dir. InputError "--backend-option: ..." for an
// unknown key or a bad value.
SlurmOptions ParseSlurmOptions(const std::vector<std::string>& extra);

// sbatch's arguments for `job` before the script's path: --parsable, the job
// name, folder, log (appended), CPUs, a time limit a minute past
// job.timeout_s (whole minutes), then the options' settings. On the command
// line rather than as #SBATCH lines, where a path with a space would break.
std::vector<std::string> SlurmSubmitArgs(const Job& job, const SlurmOptions& options);

// The batch script of `job`: each command in order, each under `timeout`
// for what is left of job.timeout_s, each appending "command INDEX STATUS
// START END" to `result_path`.tmp; on the first failure or after the last
// an "end STATUS TIMED_OUT" line and a rename to `result_path`. Runs under
// plain bash too, which is how it is tested without a cluster.
std::string SlurmJobScript(const Job& job, const std::string& result_path);

// The JobResult from a script's result file (or its .tmp when Slurm killed
// the job before the end). `scheduler_state` is Slurm's final JobState
// ("COMPLETED", "TIMEOUT", "CANCELLED", ...; empty when unknown); it decides
// when the file has no end line.
JobResult ReadSlurmResult(const Job& job, const std::string& result_path, const std::string& scheduler_state);

}  // namespace simslam
