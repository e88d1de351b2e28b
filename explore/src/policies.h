// The policy implementations behind CreatePolicy (internal to explore/).
#pragma once

#include <memory>

#include "simslam/explore/policy.h"

namespace simslam {

std::unique_ptr<ExplorationPolicy> MakeFrontierPolicy(const PolicyOptions& options);
std::unique_ptr<ExplorationPolicy> MakeRandomPolicy(const PolicyOptions& options);
// Starts the agent process; InputError when it cannot be started.
std::unique_ptr<ExplorationPolicy> MakeExternalPolicy(const PolicyOptions& options);

}  // namespace simslam
