#pragma once
/// Progress display on stderr: a bar with ETA on a terminal, a line every few seconds otherwise.
#include <atomic>
#include <chrono>
#include <thread>

#include "ntraycer/render/renderer.h"

namespace ntraycer {

/// Watches a RenderProgress from its own thread until stopped.
class ProgressDisplay {
public:
    /// Starts displaying (does nothing if quiet).
    ProgressDisplay(const RenderProgress& p, bool quiet);
    /// Stops and joins.
    ~ProgressDisplay();
    /// Stops the display and prints the final state.
    void stop();

private:
    void run();
    void print(bool final);
    const RenderProgress& p_;
    bool tty_ = false;
    bool quiet_;
    std::atomic<bool> stop_{false};
    std::chrono::steady_clock::time_point start_;
    std::thread th_;
};

}  // namespace ntraycer
