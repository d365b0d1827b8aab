#pragma once
// Helpers shared by the subcommands: parsing of command-line values (durations, sizes, sample
// ranges, regions, lists), paths, and text made safe for a terminal.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "ntraycer/core/error.h"
#include "ntraycer/core/names.h"

namespace ntraycer::app {

/// A message that quotes bytes from a file, made safe for a terminal: bytes that are not valid
/// UTF-8 and control characters other than newline and tab are shown as \xNN.
std::string printable(const std::string& s);

/// "30s", "2m", "1.5h" or plain seconds; negative or unparsable gives -1.
double parse_duration(const std::string& t);
/// "8G", "512M", "2.5GiB", "1000000" (bytes); unparsable gives -1.
double parse_bytes(const std::string& t);
/// Bytes as "1.25 GiB".
std::string gib(double bytes);
/// A 64-bit value as 16 hexadecimal digits.
std::string hex64(uint64_t h);
/// The same file (both exist) or the same normalised path.
bool same_file(const std::string& a, const std::string& b);

/// A command-line check: a finite number in [lo, hi] (CLI::Range lets NaN through, since every
/// comparison with NaN is false).
CLI::Validator finite_range(double lo, double hi);
/// A command-line check: a decimal integer in [0, 2^64 - 1], no sign (CLI11 reads "-1" as
/// 2^64 - 1 and saturates numbers that are too large).
CLI::Validator unsigned64();

/// When main() began: the time to the first sample is measured from here.
std::chrono::steady_clock::time_point process_start();
/// Seconds since t.
double seconds_since(std::chrono::steady_clock::time_point t);

/// A rectangle of the image, x1 and y1 exclusive.
struct Rect {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};
/// "a:b" (sample indices [a, b)) or "i/N" (the i-th of N equal shares of spp samples).
/// Throws UsageError.
std::pair<int, int> parse_sample_range(const std::string& t, int spp);
/// "x0,y0,x1,y1" (x1, y1 exclusive) inside a w x h image. Throws UsageError.
Rect parse_region(const std::string& t, int w, int h);
/// "i/N": the i-th (0-based) of N bands of whole rows of a w x h image. Throws UsageError.
Rect parse_tile(const std::string& t, int w, int h);

/// The non-empty items of a comma-separated list.
std::vector<std::string> split_list(const std::string& list);
/// A comma-separated list of names of enumeration E; throws UsageError naming `flag` and the
/// valid names on an unknown one.
template <typename E>
std::vector<E> parse_name_list(const std::string& flag, const std::string& list) {
    std::vector<E> out;
    for (const auto& item : split_list(list)) {
        auto v = parse_name<E>(item);
        if (!v)
            throw UsageError(flag + ": unknown \"" + item + "\" (" + names_of<E>().list() + ")");
        out.push_back(*v);
    }
    return out;
}

}  // namespace ntraycer::app
