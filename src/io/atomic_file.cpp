#include "ntraycer/io/atomic_file.h"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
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

constexpr char kTempPrefix[] = ".ntraycer-tmp-";

/// This machine's name, made safe for a file name (no '-' or '/': they delimit the fields).
std::string host_tag() {
    char h[256] = {};
    if (gethostname(h, sizeof h - 1) != 0 || !h[0]) return "host";
    std::string s(h);
    for (char& c : s)
        if (!std::isalnum((unsigned char)c)) c = '_';
    return s;
}

/// True if a process with this id runs on this machine (or may: EPERM means it exists).
bool process_alive(long pid) { return pid > 0 && (::kill(pid_t(pid), 0) == 0 || errno == EPERM); }

}  // namespace

std::string temp_file_prefix() {
    static const std::string tag = host_tag();
    return std::string(kTempPrefix) + tag + "-" + std::to_string(getpid()) + "-";
}

int remove_stale_temp_files(const std::string& folder) {
    static const std::string mine = std::string(kTempPrefix) + host_tag() + "-";
    DIR* d = ::opendir(folder.empty() ? "." : folder.c_str());
    if (!d) return 0;
    int removed = 0;
    while (dirent* e = ::readdir(d)) {
        const std::string name = e->d_name;
        if (name.compare(0, mine.size(), mine) != 0) continue;
        // ".ntraycer-tmp-HOST-PID-N-NAME": the process that wrote it
        char* end = nullptr;
        const long pid = std::strtol(name.c_str() + mine.size(), &end, 10);
        if (end == name.c_str() + mine.size() || *end != '-' || process_alive(pid)) continue;
        const fs::path p = fs::path(folder.empty() ? "." : folder) / name;
        if (::unlink(p.c_str()) == 0) ++removed;
    }
    ::closedir(d);
    return removed;
}

AtomicFile::AtomicFile(std::string dest) : dest_(std::move(dest)) {
    fs::path d(dest_);
    remove_stale_temp_files(d.parent_path().string());
    tmp_ = (d.parent_path() /
            (temp_file_prefix() + std::to_string(g_counter++) + "-" + d.filename().string()))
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

void AtomicFile::write(const void* data, size_t size) {
    const int fd = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
    if (fd < 0) throw IoError(dest_ + ": cannot create a file: " + std::strerror(errno));
    auto fail = [&](int err) {
        ::close(fd);
        throw IoError(dest_ + ": cannot write the file" +
                      (err == ENOSPC   ? std::string(": the disk is full")
                       : err == EDQUOT ? std::string(": the disk quota is exceeded")
                                       : ": " + std::string(std::strerror(err))) +
                      "; the previous file, if any, is unchanged");
    };
    const char* p = static_cast<const char*>(data);
    size_t done = 0;
    while (done < size) {
        const ssize_t n = ::write(fd, p + done, size - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) fail(n < 0 ? errno : ENOSPC);
        done += size_t(n);
    }
    if (::fsync(fd) != 0) fail(errno);
    if (::close(fd) != 0)
        throw IoError(dest_ + ": cannot write the file: " + std::strerror(errno) +
                      "; the previous file, if any, is unchanged");
    std::error_code ec;
    fs::rename(tmp_, dest_, ec);
    if (ec) throw IoError(dest_ + ": cannot move the finished file into place: " + ec.message());
    done_ = true;
}

void write_file_atomically(const std::string& dest, const void* data, size_t size) {
    AtomicFile(dest).write(data, size);
}

void remove_pending_temp_files() noexcept {
    for (int i = 0; i < kSlots; ++i)
        if (g_state[i].load() == 2) ::unlink(g_paths[i]);
}

}  // namespace ntraycer
