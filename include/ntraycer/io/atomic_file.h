#pragma once
/// Atomic file output: write a temporary sibling, flush it to disk, rename it over the
/// destination. A reader never sees a half-written file, and a crash or kill leaves the old file
/// (or none). Pending temporary files are registered so that a signal handler can remove them.
#include <string>

namespace ntraycer {

/// One atomic write in progress.
class AtomicFile {
public:
    /// Prepares a temporary name next to `dest` (same folder, so the rename is atomic).
    explicit AtomicFile(std::string dest);
    ~AtomicFile();  ///< removes the temporary file unless committed
    AtomicFile(const AtomicFile&) = delete;
    AtomicFile& operator=(const AtomicFile&) = delete;
    /// The temporary path to write.
    const std::string& temp_path() const { return tmp_; }
    /// Flushes the temporary file to disk and renames it over the destination. Throws IoError.
    void commit();

private:
    std::string dest_, tmp_;
    int slot_ = -1;
    bool done_ = false;
};

/// Removes every registered temporary file; async-signal-safe (for a second Ctrl-C).
void remove_pending_temp_files() noexcept;

}  // namespace ntraycer
