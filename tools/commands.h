// Subcommand registration for the simslam command line: each command file
// adds its CLI11 subcommand and the callback that runs it.
#pragma once

#include <CLI/CLI.hpp>

namespace simslam::cli {

void RegisterSceneCommand(CLI::App& app);
void RegisterGenerateCommand(CLI::App& app);
void RegisterEvalCommand(CLI::App& app);
void RegisterRenderCommand(CLI::App& app);
void RegisterSlamCommand(CLI::App& app);
void RegisterDepthCommand(CLI::App& app);
void RegisterExploreCommand(CLI::App& app);
void RegisterSuiteCommand(CLI::App& app);
void RegisterInfoCommand(CLI::App& app);
void RegisterPreviewCommand(CLI::App& app);
void RegisterExportCommand(CLI::App& app);

}  // namespace simslam::cli
