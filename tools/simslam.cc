// The simslam command line: one binary, one subcommand per pipeline stage.
#include <cstdio>
#include <exception>
#include <new>

#include "commands.h"
#include "simslam/core/error.h"

int main(int argc, char** argv) {
  CLI::App app{"simslam " SIMSLAM_VERSION ": synthetic RGB-D datasets and a SLAM test harness"};
  app.require_subcommand(1);
  app.set_version_flag("--version", SIMSLAM_VERSION);
  simslam::cli::RegisterSceneCommand(app);
  simslam::cli::RegisterGenerateCommand(app);
  simslam::cli::RegisterEvalCommand(app);
  simslam::cli::RegisterRenderCommand(app);
  simslam::cli::RegisterSlamCommand(app);
  simslam::cli::RegisterDepthCommand(app);
  simslam::cli::RegisterExploreCommand(app);
  simslam::cli::RegisterSuiteCommand(app);
  simslam::cli::RegisterInfoCommand(app);
  simslam::cli::RegisterPreviewCommand(app);
  simslam::cli::RegisterExportCommand(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::RuntimeError& e) {
    return e.get_exit_code();  // a command's own exit status; it has said why
  } catch (const CLI::ParseError& e) {
    // --help and --version print through CLI11 (exit 0); a usage error is
    // bad input like any other: one line, exit 2.
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);
    std::fprintf(stderr, "simslam: %s (see simslam --help)\n", e.what());
    return simslam::kExitBadInput;
  } catch (const simslam::InputError& e) {
    std::fprintf(stderr, "simslam: %s\n", e.what());
    return simslam::kExitBadInput;
  } catch (const std::bad_alloc&) {
    // Sizes are range-checked (docs/configs.md); what is left is the machine's memory.
    std::fprintf(stderr,
                 "simslam: out of memory: the camera size, frame count, scene or map resolution need more "
                 "memory than this machine has; lower them or use a larger machine\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "simslam: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
