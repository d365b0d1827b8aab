#include "ntraycer/io/input_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>

#include "ntraycer/core/error.h"

namespace ntraycer {

namespace {}  // namespace

double machine_memory_bytes() {
    double phys = double(sysconf(_SC_PHYS_PAGES)) * double(sysconf(_SC_PAGESIZE));
    std::ifstream cg("/sys/fs/cgroup/memory.max");
    std::string v;
    if (cg >> v && v != "max") {
        const double lim = std::atof(v.c_str());
        if (lim > 0 && lim < phys) phys = lim;
    }
    return phys;
}

namespace {

std::atomic<double> g_limit{0.0};

/// The type of a file that is not regular, as a phrase ("a folder"), or "" for a regular file.
const char* not_regular(mode_t m) {
    if (S_ISREG(m)) return "";
    if (S_ISDIR(m)) return "it is a folder";
    if (S_ISFIFO(m)) return "it is a FIFO (a named pipe), not a regular file";
    if (S_ISCHR(m) || S_ISBLK(m)) return "it is a device, not a regular file";
    if (S_ISSOCK(m)) return "it is a socket, not a regular file";
    return "it is not a regular file";
}

std::string size_text(double bytes) {
    char b[48];
    if (bytes >= 1024.0 * 1024 * 1024)
        std::snprintf(b, sizeof b, "%.2f GiB", bytes / (1024.0 * 1024 * 1024));
    else if (bytes >= 1024.0 * 1024)
        std::snprintf(b, sizeof b, "%.1f MiB", bytes / (1024.0 * 1024));
    else
        std::snprintf(b, sizeof b, "%.0f bytes", bytes);
    return b;
}

[[noreturn]] void refuse(const std::string& path, const std::string& what, const std::string& why) {
    throw IoError(path + ": cannot read " + what + ": " + why);
}

void check_stat(const std::string& path, const std::string& what, const struct stat& st,
                double max_bytes) {
    const char* kind = not_regular(st.st_mode);
    if (*kind) refuse(path, what, kind);
    if (double(st.st_size) > max_bytes)
        refuse(path, what,
               "it has " + std::to_string(st.st_size) + " bytes (" + size_text(double(st.st_size)) +
                   "), more than the limit of " + size_text(max_bytes) +
                   " (--max-memory; default 90% of this machine's memory)");
}

}  // namespace

double input_byte_limit() {
    double v = g_limit.load();
    if (v <= 0) {
        v = 0.9 * machine_memory_bytes();
        g_limit.store(v);
    }
    return v;
}

void set_input_byte_limit(double bytes) { g_limit.store(bytes); }

std::string open_error_reason(int err) {
    switch (err) {
        case ENOENT:
            return "no such file";
        case EACCES:
            return "permission denied";
        case ELOOP:
            return "too many levels of symbolic links (a symbolic link loop?)";
        case ENAMETOOLONG:
            return "the file name is too long";
        case ENOTDIR:
            return "a folder in its path is not a folder";
        default:
            return std::strerror(err);
    }
}

uint64_t check_input_file(const std::string& path, const std::string& what, double max_bytes) {
    if (path.empty()) refuse("(empty path)", what, "no file name given");
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) refuse(path, what, open_error_reason(errno));
    check_stat(path, what, st, max_bytes);
    return uint64_t(st.st_size);
}

std::string read_input_file(const std::string& path, const std::string& what, double max_bytes) {
    if (path.empty()) refuse("(empty path)", what, "no file name given");
    const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
    if (fd < 0) refuse(path, what, open_error_reason(errno));
    struct Closer {
        int fd;
        ~Closer() { ::close(fd); }
    } closer{fd};
    struct stat st {};
    if (::fstat(fd, &st) != 0) refuse(path, what, open_error_reason(errno));
    check_stat(path, what, st, max_bytes);
    std::string bytes;
    try {
        bytes.resize(size_t(st.st_size));
    } catch (const std::bad_alloc&) {
        refuse(path, what, "not enough memory for its " + size_text(double(st.st_size)));
    }
    size_t got = 0;
    while (got < bytes.size()) {
        const ssize_t n = ::read(fd, bytes.data() + got, bytes.size() - got);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) refuse(path, what, std::strerror(errno));
        if (n == 0) break;  // the file shrank since fstat: read what is there
        got += size_t(n);
    }
    bytes.resize(got);
    return bytes;
}

}  // namespace ntraycer
