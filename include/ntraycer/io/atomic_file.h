#pragma once
/// Atomic file output: write a temporary sibling, flush it to disk, rename it over the
/// destination. A reader never sees a half-written file, and a crash or kill leaves the old file
/// (or none). Pending temporary files are registered so that a signal handler can remove them;
/// one left by a process that was killed outright (SIGKILL, a power cut) is removed by the next
/// write to the same folder on the same machine: its name says which host and process wrote it.
#include <cstddef>
#include <string>

namespace ntraycer {

/// One atomic write in progress.
class AtomicFile {
public:
    /// Prepares a temporary name next to `dest` (same folder, so the rename is atomic).
    explicit AtomicFile(std::string dest);
    ~AtomicFile();  ///< removes the temporary file unless write() completed
    AtomicFile(const AtomicFile&) = delete;
    AtomicFile& operator=(const AtomicFile&) = delete;
    /// Writes `size` bytes to the temporary file, checking every write, the flush and the close
    /// (a full disk is an IoError, never a short file), then renames it over the destination.
    void write(const void* data, size_t size);

private:
    std::string dest_, tmp_;
    int slot_ = -1;
    bool done_ = false;
};

/// Writes a whole file atomically (AtomicFile::write). Throws IoError.
void write_file_atomically(const std::string& dest, const void* data, size_t size);

/// The start of this process's temporary file names: ".ntraycer-tmp-HOST-PID-".
std::string temp_file_prefix();
/// Removes the temporary files in `folder` that a process of this machine left that no longer
/// runs (never another live process's, nor another machine's on a shared folder); returns how
/// many.
int remove_stale_temp_files(const std::string& folder);

/// Removes every registered temporary file; async-signal-safe (for a second Ctrl-C).
void remove_pending_temp_files() noexcept;

}  // namespace ntraycer
