// The suite backends' test fixture: a temporary folder and jobs made of
// /bin/sh command lines, shared by the local and Slurm backend tests.
#pragma once

#include <string>
#include <vector>

#include "simslam/suite/backend.h"
#include "test_support.h"

namespace simslam::test {

class ShellJobTest : public TempDirTest {
 protected:
  Job ShellJob(const std::string& name, std::vector<std::string> lines, double timeout_s = 0.0) {
    Job job;
    job.name = name;
    job.work_dir = dir_.string();
    job.log_path = Path(name + ".log");
    job.timeout_s = timeout_s;
    for (const std::string& l : lines) job.commands.push_back({"/bin/sh", "-c", l});
    return job;
  }
};

}  // namespace simslam::test
