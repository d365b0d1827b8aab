#pragma once
// The subcommands. Each add_*_command registers its options with the command line and returns
// the subcommand with the function that runs it once the line is parsed. A run returns the exit
// code; errors are thrown as the types of core/error.h, which main() maps to exit codes.
#include <CLI/CLI.hpp>
#include <functional>

namespace ntraycer::app {

/// A registered subcommand.
struct Subcommand {
    CLI::App* cli = nullptr;   ///< its options (parsed() says it was chosen)
    std::function<int()> run;  ///< runs it with the parsed options
};

Subcommand add_render_command(CLI::App& app);   ///< render: a scene or model to an image
Subcommand add_merge_command(CLI::App& app);    ///< merge: part files into one image
Subcommand add_study_command(CLI::App& app);    ///< study: error against render time
Subcommand add_plan_command(CLI::App& app);     ///< plan: the render plan, no rendering
Subcommand add_inspect_command(CLI::App& app);  ///< inspect: the import report, no rendering

}  // namespace ntraycer::app
