#pragma once
/// @file Commands.h
/// @brief The subcommands of `handvdb`. Each file cmd_NAME.cpp adds one subcommand to the app and
/// sets its callback; the callbacks throw handvdb::Error for bad input, which main() prints as one
/// line and turns into exit code 1.

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

namespace handvdb::cli {

/// Splits "a, b,c" into {"a", "b", "c"} (blanks trimmed, empty items dropped).
std::vector<std::string> splitList(const std::string& commaSeparated);

/// Adds --skin-smoothing MM (FrameOptions::skinSmoothingMm; checkFrameOptions checks it).
void addSkinSmoothingOption(CLI::App& cmd, double& skinSmoothingMm);

void addPrepareCommand(CLI::App& app);
void addSampleCommand(CLI::App& app);
void addInfoCommand(CLI::App& app);
void addSkeletonCommand(CLI::App& app);
void addMeshCommand(CLI::App& app);
void addRenderCommand(CLI::App& app);
void addValidateCommand(CLI::App& app);
void addCompareCommand(CLI::App& app);
void addConvergeCommand(CLI::App& app);
void addAnimateCommand(CLI::App& app);
void addDemoCommand(CLI::App& app);

} // namespace handvdb::cli
