#include "ntraycer/io/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cstring>
#include <filesystem>

#include "ntraycer/core/error.h"

namespace ntraycer {

namespace fs = std::filesystem;

namespace {

// A few fixed slots, so the signal handler touches no allocator. A slot is claimed (state 1),
// its path written, then published (state 2); the handler only reads published slots.
constexpr int kSlots = 8;
constexpr size_t kPathMax = 4096;
char g_paths[kSlots][kPathMax];
std::atomic<int> g_state[kSlots];

int claim_slot(const std::string& path) {
    if (path.size() >= kPathMax) return -1;
    for (int i = 0; i < kSlots; ++i) {
        int expected = 0;
        if (g_state[i].compare_exchange_strong(expected, 1)) {
            std::memcpy(g_paths[i], path.c_str(), path.size() + 1);
            g_state[i].store(2);
            return i;
        }
    }
    return -1;
}

std::atomic<unsigned> g_counter{0};

}  // namespace

AtomicFile::AtomicFile(std::string dest) : dest_(std::move(dest)) {
    fs::path d(dest_);
    tmp_ = (d.parent_path() / (".ntraycer-tmp-" + std::to_string(getpid()) + "-" +
                               std::to_string(g_counter++) + "-" + d.filename().string()))
               .string();
    slot_ = claim_slot(tmp_);
}

AtomicFile::~AtomicFile() {
    if (!done_) {
        std::error_code ec;
        fs::remove(tmp_, ec);
    }
    if (slot_ >= 0) g_state[slot_].store(0);
}

void AtomicFile::commit() {
    int fd = ::open(tmp_.c_str(), O_RDONLY);
    bool synced = fd >= 0 && ::fsync(fd) == 0;
    if (fd >= 0) ::close(fd);
    if (!synced) throw IoError(dest_ + ": cannot flush the finished file to disk");
    std::error_code ec;
    fs::rename(tmp_, dest_, ec);
    if (ec) throw IoError(dest_ + ": cannot move the finished file into place: " + ec.message());
    done_ = true;
}

void remove_pending_temp_files() noexcept {
    for (int i = 0; i < kSlots; ++i)
        if (g_state[i].load() == 2) ::unlink(g_paths[i]);
}

}  // namespace ntraycer
