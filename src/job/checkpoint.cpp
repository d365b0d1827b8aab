#include "ntraycer/job/checkpoint.h"

#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "ntraycer/core/error.h"
#include "ntraycer/io/atomic_file.h"
#include "ntraycer/io/input_file.h"
#include "ntraycer/io/json_reader.h"
#include "ntraycer/io/scene_json.h"

namespace ntraycer {

// Layout: "NTCKPT1\n", one line of JSON (the header), then the sums, sums of squares and even
// sums as little-endian doubles (3 per pixel each), with "first_hit" the first-hit values
// (Film::kAux per pixel) after them, with "adaptive" each pixel's sample count (int32) after
// those, then the FNV-1a hash of all bytes before it.
namespace {
constexpr char kMagic[] = "NTCKPT1\n";
constexpr size_t kMagicLen = 8;
constexpr size_t kMaxHeader = 1 << 16;

/// The checksum of a checkpoint: FNV-1a 64 of every byte before it (writer and reader both).
uint64_t payload_hash(const std::string& bytes, size_t end) {
    return fnv1a64(bytes.substr(0, end));
}
}  // namespace

void write_checkpoint(const std::string& path, const Film& film, const CheckpointInfo& info) {
    nlohmann::json h = {{"version", info.version},
                        {"scene_hash", info.scene_hash},
                        {"settings", info.settings},
                        {"image_width", info.image_width},
                        {"image_height", info.image_height},
                        {"x0", film.x0()},
                        {"y0", film.y0()},
                        {"width", film.width()},
                        {"height", film.height()},
                        {"sample_begin", film.sample_begin()},
                        {"samples", film.samples()},
                        {"first_hit", film.has_aux()},
                        {"adaptive", film.adaptive()}};
    std::string bytes = std::string(kMagic, kMagicLen) + h.dump() + "\n";
    for (const std::vector<double>* v :
         {&film.sums(), &film.sums_sq(), &film.sums_even(), &film.aux()})
        if (!v->empty())
            bytes.append(reinterpret_cast<const char*>(v->data()), v->size() * sizeof(double));
    if (film.adaptive())
        bytes.append(reinterpret_cast<const char*>(film.counts().data()),
                     film.counts().size() * sizeof(int32_t));
    uint64_t hash = payload_hash(bytes, bytes.size());
    bytes.append(reinterpret_cast<const char*>(&hash), sizeof hash);
    write_file_atomically(path, bytes.data(), bytes.size());
}

Film read_checkpoint(const std::string& path, CheckpointInfo& info) {
    auto bad = [&](const std::string& what) -> IoError {
        return IoError(path + ": not a usable checkpoint: " + what);
    };
    std::error_code ec;
    if (!std::filesystem::exists(std::filesystem::symlink_status(path, ec)))
        throw IoError(path + ": no checkpoint to resume (run with --checkpoint first)");
    const std::string bytes = read_input_file(path, "checkpoint");
    if (bytes.size() < kMagicLen + 8 || bytes.compare(0, kMagicLen, kMagic) != 0)
        throw bad("it does not start with the NTCKPT1 signature");
    size_t eol = bytes.find('\n', kMagicLen);
    if (eol == std::string::npos || eol - kMagicLen > kMaxHeader) throw bad("no header line");
    check_json_depth(bytes.data() + kMagicLen, eol - kMagicLen, path);
    nlohmann::json h = nlohmann::json::parse(bytes.begin() + long(kMagicLen),
                                             bytes.begin() + long(eol), nullptr, false);
    if (h.is_discarded() || !h.is_object()) throw bad("the header is not JSON");
    auto get_int = [&](const char* key, long lo, long hi) {
        auto it = h.find(key);
        if (it == h.end() || !it->is_number_integer() || it->get<long>() < lo ||
            it->get<long>() > hi)
            throw bad(std::string("header field \"") + key + "\" missing or outside [" +
                      std::to_string(lo) + ", " + std::to_string(hi) + "]");
        return int(it->get<long>());
    };
    auto get_str = [&](const char* key) {
        auto it = h.find(key);
        if (it == h.end() || !it->is_string())
            throw bad(std::string("header field \"") + key + "\" missing");
        return it->get<std::string>();
    };
    info.version = get_str("version");
    info.scene_hash = get_str("scene_hash");
    info.settings = get_str("settings");
    info.image_width = get_int("image_width", 1, 65536);
    info.image_height = get_int("image_height", 1, 65536);
    int x0 = get_int("x0", 0, info.image_width - 1), y0 = get_int("y0", 0, info.image_height - 1);
    int w = get_int("width", 1, info.image_width - x0);
    int hgt = get_int("height", 1, info.image_height - y0);
    int begin = get_int("sample_begin", 0, 1 << 24);
    int samples = get_int("samples", 0, (1 << 24) - begin);
    auto first_hit_field = h.find("first_hit");
    if (first_hit_field == h.end() || !first_hit_field->is_boolean())
        throw bad("header field \"first_hit\" missing or not true/false");
    const bool first_hit = first_hit_field->get<bool>();
    auto adaptive_field = h.find("adaptive");
    if (adaptive_field == h.end() || !adaptive_field->is_boolean())
        throw bad("header field \"adaptive\" missing or not true/false");
    const bool adaptive = adaptive_field->get<bool>();
    info.first_hit = first_hit;
    size_t values = size_t(w) * size_t(hgt) * 3;
    size_t aux_values = first_hit ? size_t(w) * size_t(hgt) * Film::kAux : 0;
    size_t count_values = adaptive ? size_t(w) * size_t(hgt) : 0;
    size_t expect =
        eol + 1 + (3 * values + aux_values) * sizeof(double) + count_values * sizeof(int32_t) + 8;
    if (bytes.size() != expect)
        throw bad("it has " + std::to_string(bytes.size()) + " bytes where its header implies " +
                  std::to_string(expect) + " (truncated or corrupted)");
    uint64_t stored;
    std::memcpy(&stored, bytes.data() + expect - 8, 8);
    if (payload_hash(bytes, expect - 8) != stored)
        throw bad("its checksum does not match (corrupted)");
    Film film(w, hgt, x0, y0, begin, first_hit);
    const char* p = bytes.data() + eol + 1;
    for (std::vector<double>* v : {&film.sums(), &film.sums_sq(), &film.sums_even(), &film.aux()}) {
        if (v->empty()) continue;  // no first-hit layers (memcpy must not see a null pointer)
        std::memcpy(v->data(), p, v->size() * sizeof(double));
        p += v->size() * sizeof(double);
    }
    film.set_samples(samples);
    if (adaptive) {
        film.enable_adaptive();
        std::memcpy(film.counts().data(), p, count_values * sizeof(int32_t));
        // Every pixel holds samples [begin, begin + count), count in [1, samples]; those below
        // the film's count stopped earlier.
        for (int y = 0; y < hgt; ++y)
            for (int x = 0; x < w; ++x) {
                const int c = film.count(x, y);
                if (c < 1 || c > samples)
                    throw bad("pixel (" + std::to_string(x0 + x) + ", " + std::to_string(y0 + y) +
                              ") holds " + std::to_string(c) + " samples, outside [1, " +
                              std::to_string(samples) + "]");
                if (c < samples) film.set_done(x, y);
            }
    }
    return film;
}

}  // namespace ntraycer
