// ntraycer command line: parse arguments -> run the chosen subcommand -> map its error to an
// exit code. Exit codes: 0 success; 1 bad scene, unreadable input, unwritable output or out of
// memory; 2 usage error; 3 internal error (a bug, never caused by input); 128 + N stopped by
// signal N (130 SIGINT, 143 SIGTERM).
#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>
#include <new>

#include "cli_util.h"
#include "commands.h"
#include "ntraycer/core/error.h"
#include "ntraycer/io/image_module.h"
#include "ntraycer/version.h"
#include "signals.h"

using namespace ntraycer;

namespace {

int run_main(int argc, char** argv) {
    CLI::App cli{"ntraycer: a physically based Monte Carlo path tracer", "ntraycer"};
    cli.set_version_flag("--version", std::string("ntraycer ") + NTRAYCER_VERSION);
    cli.require_subcommand(1);
    const app::Subcommand commands[] = {app::add_render_command(cli), app::add_merge_command(cli),
                                        app::add_study_command(cli), app::add_plan_command(cli),
                                        app::add_inspect_command(cli)};
    app::install_signal_handlers();
    try {
        cli.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return cli.exit(e) == 0 ? 0 : 2;
    }
    try {
        for (const auto& c : commands)
            if (c.cli->parsed()) return c.run();
    } catch (const UsageError& e) {
        std::cerr << "ntraycer: error: " << app::printable(e.what()) << "\n";
        return 2;
    } catch (const SceneError& e) {
        std::cerr << app::printable(e.what()) << "\n";
        return 1;
    } catch (const IoError& e) {
        std::cerr << "ntraycer: error: " << app::printable(e.what()) << "\n";
        return 1;
    } catch (const std::bad_alloc&) {
        // Sizes read from input are checked against --max-memory before they are allocated;
        // what remains is the machine running out (other processes, overcommit refused).
        std::cerr << "ntraycer: error: out of memory (lower the resolution, the scene's size "
                     "or other processes' memory; --max-memory sets the limit ntraycer plans "
                     "with)\n";
        return 1;
    } catch (const std::filesystem::filesystem_error& e) {
        // A path that the file system refused (a symbolic link loop, a name too long, a
        // permission): the message names the path.
        std::cerr << "ntraycer: error: " << app::printable(e.path1().string()) << ": "
                  << app::printable(e.code().message()) << "\n";
        return 1;
    } catch (const std::exception& e) {
        std::cerr << "ntraycer: internal error: " << app::printable(e.what()) << "\n";
        return 3;
    }
    return 2;
}

}  // namespace

int main(int argc, char** argv) {
    const int rc = run_main(argc, argv);
    finish_image_module_loads();
    return rc;
}
