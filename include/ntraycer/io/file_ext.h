#pragma once
/// The lower-cased extension of a path (".glb"), which decides formats everywhere in io/.
#include <cctype>
#include <filesystem>
#include <string>

namespace ntraycer {

/// Extension of path including the dot, lower-cased; "" if none.
inline std::string lower_extension(const std::string& path) {
    std::string e = std::filesystem::path(path).extension().string();
    for (auto& c : e) c = char(std::tolower(static_cast<unsigned char>(c)));
    return e;
}

}  // namespace ntraycer
