#pragma once
// SIGINT and SIGTERM: while a render renders, the first one asks it to stop after abandoning the
// pass in flight (the completed samples are written); a second one, or any one while nothing is
// worth keeping (parsing, loading, building the scene) or during a command that cannot stop
// early, removes pending temporary files and quits at once.
#include <atomic>

namespace ntraycer::app {

/// Installs the handlers (once, before any work).
void install_signal_handlers();
/// Says whether the running command stops at its next pass boundary on a signal (a render) or
/// quits at once (the others).
void set_cancellable(bool on);
/// Set by the first signal of a cancellable command.
const std::atomic<bool>& cancel_flag();
/// The exit code a signal asks for (128 + its number), 0 if none arrived.
int signal_exit_code();

}  // namespace ntraycer::app
