// The execution seam of `simslam suite`: where a scenario's commands run.
// The suite hands a backend jobs (a list of commands run one after another
// in a folder, with a time limit) and waits for them; it never starts a
// process itself. `local` runs them as child processes on this machine.
//
// Adding a backend (e.g. `slurm`): write suite/src/backend_<name>.cc with a
// class implementing Backend and a factory
//   std::unique_ptr<Backend> Create<Name>Backend(const BackendOptions&);
// declare the factory below and add its name to CreateBackend's table in
// backend.cc. What a backend must guarantee:
//   - Submit returns at once (it queues; it never waits for the job to run);
//   - the commands of one job run in order, in `work_dir`, each one's stdout
//     and stderr appended to `log_path`; the first that fails (non-zero exit,
//     a signal) ends the job, and the rest do not run;
//   - `timeout_s` bounds the whole job; when it passes, the job's processes
//     are killed and the result says timed_out;
//   - WaitAny returns each submitted job exactly once, in any order.
// Paths in jobs are absolute and the file system is shared with the suite
// process (a cluster backend needs the output and cache folders on a shared
// file system).
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace simslam {

struct Job {
  std::string name;                                // for progress lines and a scheduler's job name
  std::vector<std::vector<std::string>> commands;  // argv lists; argv[0] an absolute path
  std::string work_dir;                            // absolute, exists before Submit
  std::string log_path;                            // absolute; created or appended to
  double timeout_s = 0.0;                          // whole job, seconds; 0 = no limit
};

struct JobResult {
  bool ok = false;                     // every command ran and exited 0
  int exit_status = 0;                 // of the failing command: its exit code, or 128 + signal
  bool timed_out = false;              // killed at timeout_s
  int failed_command = -1;             // index into Job::commands of the failing one; -1 when ok
  std::vector<double> command_wall_s;  // wall seconds of each command that ran
  double wall_s = 0.0;                 // the whole job
  std::string message;                 // one line when not ok: what failed
};

struct BackendOptions {
  int parallel = 1;                // local: jobs running at once (-j)
  std::vector<std::string> extra;  // backend-specific settings ("key=value"), passed through
};

class Backend {
 public:
  virtual ~Backend() = default;
  // Queues a job; returns its id (unique within this backend).
  virtual int Submit(Job job) = 0;
  // Blocks until one submitted job has finished and not yet been returned.
  // Precondition: such a job exists.
  virtual std::pair<int, JobResult> WaitAny() = 0;
  virtual std::string Name() const = 0;
};

// The backend called `name` ("local"); InputError naming the known ones
// otherwise, or when the options make no sense for it.
std::unique_ptr<Backend> CreateBackend(const std::string& name, const BackendOptions& options);
// The names CreateBackend knows, for --help and messages.
std::vector<std::string> BackendNames();

std::unique_ptr<Backend> CreateLocalBackend(const BackendOptions& options);
std::unique_ptr<Backend> CreateSlurmBackend(const BackendOptions& options);  // backend_slurm.cc

}  // namespace simslam
