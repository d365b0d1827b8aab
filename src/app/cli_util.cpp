#include "cli_util.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace ntraycer::app {

namespace fs = std::filesystem;

std::string printable(const std::string& s) {
    std::string out;
    auto hex = [&](unsigned char c) {
        char b[5];
        std::snprintf(b, sizeof b, "\\x%02X", c);
        out += b;
    };
    for (size_t i = 0; i < s.size();) {
        unsigned char c = (unsigned char)s[i];
        size_t len = c < 0x80           ? 1
                     : (c >> 5) == 0x6  ? 2
                     : (c >> 4) == 0xE  ? 3
                     : (c >> 3) == 0x1E ? 4
                                        : 0;
        bool ok = len > 0 && i + len <= s.size() && !(len == 2 && c < 0xC2);
        for (size_t k = 1; ok && k < len; ++k) ok = ((unsigned char)s[i + k] >> 6) == 0x2;
        if (!ok) {
            hex(c);
            ++i;
        } else if (len == 1 && c < 0x20 && c != '\n' && c != '\t') {
            hex(c);
            ++i;
        } else {
            out.append(s, i, len);
            i += len;
        }
    }
    return out;
}

namespace {

/// A number followed by a unit ("30s", "8G"): false if t does not start with a number.
bool number_and_unit(const std::string& t, double& value, std::string& unit) {
    size_t pos = 0;
    try {
        value = std::stod(t, &pos);
    } catch (...) {
        return false;
    }
    unit = t.substr(pos);
    return true;
}

}  // namespace

double parse_duration(const std::string& t) {
    double v = -1;
    std::string unit;
    if (!number_and_unit(t, v, unit)) return -1;
    double scale = unit.empty() || unit == "s"    ? 1
                   : unit == "ms"                 ? 1e-3
                   : unit == "m" || unit == "min" ? 60
                   : unit == "h"                  ? 3600
                                                  : -1;
    if (scale < 0 || !(v > 0) || !std::isfinite(v)) return -1;
    return v * scale;
}

double parse_bytes(const std::string& t) {
    double v = -1;
    std::string u;
    if (!number_and_unit(t, v, u)) return -1;
    for (auto& c : u) c = char(std::toupper((unsigned char)c));
    if (u.size() > 1 && u.back() == 'B') u.pop_back();
    if (u.size() > 1 && u.back() == 'I') u.pop_back();
    double scale = u.empty() || u == "B" ? 1
                   : u == "K"            ? 1024.0
                   : u == "M"            ? 1024.0 * 1024
                   : u == "G"            ? 1024.0 * 1024 * 1024
                   : u == "T"            ? 1024.0 * 1024 * 1024 * 1024
                                         : -1;
    if (scale < 0 || !(v > 0) || !std::isfinite(v)) return -1;
    return v * scale;
}

std::string gib(double bytes) {
    char b[32];
    std::snprintf(b, sizeof b, "%.2f GiB", bytes / (1024.0 * 1024 * 1024));
    return b;
}

std::string hex64(uint64_t h) {
    char b[17];
    std::snprintf(b, sizeof b, "%016llx", (unsigned long long)h);
    return b;
}

bool same_file(const std::string& a, const std::string& b) {
    std::error_code ec;
    if (fs::exists(a, ec) && fs::exists(b, ec)) return fs::equivalent(a, b, ec);
    return fs::weakly_canonical(a, ec) == fs::weakly_canonical(b, ec);
}

CLI::Validator finite_range(double lo, double hi) {
    std::ostringstream desc;
    desc << "FINITE in [" << lo << " - " << hi << "]";
    return CLI::Validator(
        [lo, hi](std::string& s) -> std::string {
            double v = 0;
            size_t pos = 0;
            try {
                v = std::stod(s, &pos);
            } catch (...) {
                return "expected a number, found \"" + s + "\"";
            }
            if (pos != s.size() || !std::isfinite(v))
                return "expected a finite number, found \"" + s + "\"";
            if (v < lo || v > hi) {
                std::ostringstream m;
                m << "expected a number in [" << lo << ", " << hi << "], found " << s;
                return m.str();
            }
            return {};
        },
        desc.str());
}

CLI::Validator unsigned64() {
    return CLI::Validator(
        [](std::string& s) -> std::string {
            const std::string why =
                "expected an integer from 0 to 18446744073709551615, found \"" + s + "\"";
            if (s.empty() || s.size() > 20 ||
                s.find_first_not_of("0123456789") != std::string::npos)
                return why;
            if (s.size() == 20 && s > "18446744073709551615") return why;
            return {};
        },
        "UINT64");
}

namespace {
const std::chrono::steady_clock::time_point g_start = std::chrono::steady_clock::now();
}  // namespace

std::chrono::steady_clock::time_point process_start() { return g_start; }

double seconds_since(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

std::pair<int, int> parse_sample_range(const std::string& t, int spp) {
    int a = -1, b = -1;
    char sep = 0, extra = 0;
    std::istringstream ss(t);
    bool ok = bool(ss >> a >> sep >> b) && !(ss >> extra);
    if (ok && sep == '/') {
        if (b < 1 || a < 0 || a >= b || b > spp)
            throw UsageError("--samples I/N expects 0 <= I < N <= spp (" + std::to_string(spp) +
                             "), found \"" + t + "\"");
        return {int(int64_t(spp) * a / b), int(int64_t(spp) * (a + 1) / b)};
    }
    if (!ok || sep != ':' || a < 0 || b <= a || b > (1 << 24))
        throw UsageError(
            "--samples expects BEGIN:END with 0 <= BEGIN < END <= 16777216, or I/N, "
            "found \"" +
            t + "\"");
    return {a, b};
}

Rect parse_region(const std::string& t, int w, int h) {
    Rect r;
    char c1 = 0, c2 = 0, c3 = 0, extra = 0;
    std::istringstream ss(t);
    if (!(ss >> r.x0 >> c1 >> r.y0 >> c2 >> r.x1 >> c3 >> r.y1) || c1 != ',' || c2 != ',' ||
        c3 != ',' || (ss >> extra) || r.x0 < 0 || r.y0 < 0 || r.x1 > w || r.y1 > h ||
        r.x1 <= r.x0 || r.y1 <= r.y0)
        throw UsageError("--region expects X0,Y0,X1,Y1 (X1, Y1 exclusive) inside the " +
                         std::to_string(w) + "x" + std::to_string(h) + " image, found \"" + t +
                         "\"");
    return r;
}

Rect parse_tile(const std::string& t, int w, int h) {
    int i = -1, n = 0;
    char slash = 0, extra = 0;
    std::istringstream ss(t);
    if (!(ss >> i >> slash >> n) || slash != '/' || (ss >> extra) || n < 1 || i < 0 || i >= n ||
        n > h)
        throw UsageError("--tile expects I/N with 0 <= I < N <= image height, found \"" + t + "\"");
    return Rect{0, int(int64_t(h) * i / n), w, int(int64_t(h) * (i + 1) / n)};
}

std::vector<std::string> split_list(const std::string& list) {
    std::vector<std::string> out;
    std::stringstream ss(list);
    for (std::string item; std::getline(ss, item, ',');)
        if (!item.empty()) out.push_back(item);
    return out;
}

}  // namespace ntraycer::app
