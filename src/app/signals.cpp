#include "signals.h"

#include <signal.h>
#include <unistd.h>

#include "ntraycer/io/atomic_file.h"

namespace ntraycer::app {

namespace {

std::atomic<bool> g_cancel{false};
std::atomic<int> g_signal{0};
std::atomic<bool> g_cancellable{false};

extern "C" void on_signal(int sig) {
    if (g_signal.exchange(sig) != 0 || !g_cancellable.load()) {
        const char quit[] = "\nntraycer: interrupted; stopped at once, nothing written\n";
        ssize_t ignored = write(STDERR_FILENO, quit, sizeof quit - 1);
        (void)ignored;
        remove_pending_temp_files();
        _exit(128 + sig);
    }
    g_cancel.store(true);
    const char msg[] =
        "\nntraycer: interrupted; finishing with the completed samples (again to quit at once)\n";
    ssize_t ignored = write(STDERR_FILENO, msg, sizeof msg - 1);
    (void)ignored;
}

}  // namespace

void install_signal_handlers() {
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
}

void set_cancellable(bool on) { g_cancellable.store(on); }

const std::atomic<bool>& cancel_flag() { return g_cancel; }

int signal_exit_code() {
    const int s = g_signal.load();
    return s ? 128 + s : 0;
}

}  // namespace ntraycer::app
