#include "ntraycer/render/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <string>

namespace ntraycer {

ProgressDisplay::ProgressDisplay(const RenderProgress& p, bool quiet) : p_(p), quiet_(quiet) {
    start_ = std::chrono::steady_clock::now();
    if (quiet_) return;
    tty_ = isatty(STDERR_FILENO) != 0;
    th_ = std::thread([this] { run(); });
}

ProgressDisplay::~ProgressDisplay() { stop(); }

void ProgressDisplay::stop() {
    if (!th_.joinable()) return;
    stop_ = true;
    th_.join();
    print(true);
}

void ProgressDisplay::run() {
    auto last_line = std::chrono::steady_clock::now();
    while (!stop_) {
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
        if (stop_) break;
        auto now = std::chrono::steady_clock::now();
        if (tty_ || now - last_line >= std::chrono::seconds(5)) {
            print(false);
            last_line = now;
        }
    }
}

static std::string fmt_seconds(double s) {
    char b[32];
    if (s < 60)
        std::snprintf(b, sizeof b, "%.1fs", s);
    else
        std::snprintf(b, sizeof b, "%dm%02ds", int(s) / 60, int(s) % 60);
    return b;
}

void ProgressDisplay::print(bool final) {
    uint64_t total = p_.total ? p_.total : 1;
    uint64_t done = p_.done.load();
    double frac = std::min(1.0, double(done) / double(total));
    double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    std::string eta = frac > 0 ? fmt_seconds(el / frac - el) : "?";
    if (tty_) {
        const int w = 40;
        int fill = int(frac * w);
        std::fprintf(stderr, "\r[%s%s] %5.1f%%  elapsed %s  eta %s   ",
                     std::string(size_t(fill), '#').c_str(),
                     std::string(size_t(w - fill), '.').c_str(), 100 * frac,
                     fmt_seconds(el).c_str(), final ? "0.0s" : eta.c_str());
        if (final) std::fputc('\n', stderr);
    } else if (!final) {
        std::fprintf(stderr, "render: %5.1f%% elapsed %s eta %s\n", 100 * frac,
                     fmt_seconds(el).c_str(), eta.c_str());
    }
    std::fflush(stderr);
}

}  // namespace ntraycer
