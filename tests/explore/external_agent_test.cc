// The external-agent protocol end to end with a Python agent, and the
// one-line errors for agents that exit, print garbage or stall.
#include <gtest/gtest.h>

#include "simslam/core/error.h"
#include "simslam/explore/policy.h"

namespace simslam {
namespace {

// A timeout short enough for the test, long enough for Python to start.
constexpr double kShortTimeoutS = 2.0;

PolicyOptions AgentOptions(const std::string& mode) {
  PolicyOptions options;
  options.agent_command =
      std::string("/usr/bin/python3 ") + SIMSLAM_SOURCE_DIR + "/tests/explore/agent_fixture.py " + mode;
  options.agent_timeout_s = kShortTimeoutS;
  return options;
}

ExploreObservation Observation(int step) {
  ExploreObservation observation;
  observation.step = step;
  observation.t_ns = step * 250'000'000LL;
  observation.T_world_camera = SE3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(1, 2, 0.5));
  observation.rgb_path = "/data/rgb/" + std::to_string(step) + ".png";
  observation.depth_path = "/data/depth/" + std::to_string(step) + ".png";
  return observation;
}

// The error message for the first Decide of an agent in `mode`.
std::string FirstError(const std::string& mode) {
  std::unique_ptr<ExplorationPolicy> policy = CreatePolicy("external", AgentOptions(mode));
  try {
    policy->Decide(Observation(0));
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ExternalAgent, SpeaksTheProtocol) {
  std::unique_ptr<ExplorationPolicy> policy = CreatePolicy("external", AgentOptions("rule"));
  EXPECT_EQ(policy->Decide(Observation(0)).action.kind, ExploreAction::kForward);
  ExploreObservation bumped = Observation(1);
  bumped.bumped = true;
  EXPECT_EQ(policy->Decide(bumped).action.kind, ExploreAction::kTurnLeft);
  ExploreObservation lost = Observation(2);
  lost.T_world_camera.reset();
  lost.tracking = TrackingState::kLost;
  EXPECT_EQ(policy->Decide(lost).action.kind, ExploreAction::kTurnRight);
  ExploreObservation spaced = Observation(3);
  spaced.rgb_path = "/data/turn me 100%.png";  // percent-encoded on the wire, decoded by the agent
  EXPECT_EQ(policy->Decide(spaced).action.kind, ExploreAction::kTurnRight);
  EXPECT_EQ(policy->Decide(Observation(4)).action.kind, ExploreAction::kForward);
  const ExploreDecision done = policy->Decide(Observation(5));
  EXPECT_TRUE(done.done);
  EXPECT_FALSE(done.reason.empty());
}

TEST(ExternalAgent, AnAgentThatExitsIsAOneLineError) {
  const std::string message = FirstError("exit");
  EXPECT_NE(message.find("external agent '"), std::string::npos) << message;
  EXPECT_NE(message.find("agent_fixture.py exit"), std::string::npos) << message;
  EXPECT_NE(message.find("exited with status 3"), std::string::npos) << message;
  EXPECT_NE(message.find("giving up"), std::string::npos) << message;  // its stderr's last line
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
}

TEST(ExternalAgent, GarbageIsAOneLineErrorQuotingIt) {
  const std::string message = FirstError("garbage");
  EXPECT_NE(message.find("printed 'jump'"), std::string::npos) << message;
  EXPECT_NE(message.find("forward, left, right, stop or done"), std::string::npos) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
}

TEST(ExternalAgent, AStalledAgentTimesOut) {
  const std::string message = FirstError("sleep");
  EXPECT_NE(message.find("no answer to step 0 within 2 s"), std::string::npos) << message;
}

TEST(ExternalAgent, ACommandThatDoesNotExistFailsAtTheFirstStep) {
  PolicyOptions options;
  options.agent_command = "/nonexistent/agent --flag";
  options.agent_timeout_s = kShortTimeoutS;
  std::unique_ptr<ExplorationPolicy> policy = CreatePolicy("external", options);
  try {
    policy->Decide(Observation(0));
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("exited with status 127"), std::string::npos) << message;
    EXPECT_NE(message.find("/nonexistent/agent"), std::string::npos) << message;
  }
}

TEST(ExternalAgent, VelocityInDiscreteModeIsRejected) {
  PolicyOptions options;
  options.agent_command = "read greeting; read obs; echo 'vel 0.2 0.1'";
  options.agent_timeout_s = kShortTimeoutS;
  std::unique_ptr<ExplorationPolicy> policy = CreatePolicy("external", options);
  EXPECT_THROW(policy->Decide(Observation(0)), InputError);
  options.mode = ActionMode::kContinuous;
  std::unique_ptr<ExplorationPolicy> continuous = CreatePolicy("external", options);
  const ExploreDecision decision = continuous->Decide(Observation(0));
  EXPECT_EQ(decision.action.kind, ExploreAction::kVelocity);
  EXPECT_DOUBLE_EQ(decision.action.v_mps, 0.2);
  EXPECT_DOUBLE_EQ(decision.action.omega_radps, 0.1);
}

}  // namespace
}  // namespace simslam
