#pragma once
/// Every file ntraycer reads goes through here first: it must be a regular file (not a folder,
/// FIFO, device or socket, which would hang a read or never end it) of at most a byte limit,
/// checked before a byte is read. Messages name the file, what it was read as, and the reason.
#include <cstdint>
#include <string>

namespace ntraycer {

/// Physical memory, or the cgroup's memory limit where that is lower.
double machine_memory_bytes();
/// The byte limit for inputs when a caller gives none: 90 % of the machine's memory (or its
/// cgroup limit), unless set_input_byte_limit changed it (render's --max-memory).
double input_byte_limit();
/// Sets the default byte limit for inputs.
void set_input_byte_limit(double bytes);

/// Checks that `path` names a regular file of at most max_bytes, for readers that open it
/// themselves (the image libraries); returns its size. `what` says what the file was read as
/// ("scene file", "MTL library"). Throws IoError: "PATH: cannot read WHAT: it is a folder".
uint64_t check_input_file(const std::string& path, const std::string& what,
                          double max_bytes = input_byte_limit());

/// Reads a whole regular file of at most max_bytes. The file is opened without blocking (a FIFO
/// never stalls the open) and its type and size are checked on the open descriptor, so it
/// cannot change between the check and the read; at most the checked size is read. Throws
/// IoError as check_input_file does.
std::string read_input_file(const std::string& path, const std::string& what,
                            double max_bytes = input_byte_limit());

/// The reason a file cannot be opened, in words, for an errno value ("no such file",
/// "permission denied", "too many levels of symbolic links").
std::string open_error_reason(int err);

}  // namespace ntraycer
