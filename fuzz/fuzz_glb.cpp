// libFuzzer target: a .glb file through the CLI's load path. The mutator changes the JSON chunk's
// structure as the .gltf target does (json_mutator.h) and repacks the container with its binary
// chunk unchanged and the lengths fixed; one time in four, or where the container does not
// parse, it flips bytes.
#include <vector>

#include "fuzz_common.h"
#include "gltf_vocabulary.h"

namespace {

uint32_t le32(const uint8_t* p) {
    return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
}

void put32(uint8_t* p, uint32_t v) {
    for (int i = 0; i < 4; ++i) p[i] = uint8_t(v >> (8 * i));
}

}  // namespace

extern "C" size_t LLVMFuzzerCustomMutator(uint8_t* data, size_t size, size_t max_size,
                                          unsigned int seed) {
    // 12-byte header ("glTF", version, length), then the JSON chunk (length, "JSON", bytes).
    if (seed % 4 == 0 || size < 20 || std::memcmp(data, "glTF", 4) != 0 ||
        std::memcmp(data + 16, "JSON", 4) != 0)
        return LLVMFuzzerMutate(data, size, max_size);
    const size_t json_len = le32(data + 12);
    if (json_len > size - 20) return LLVMFuzzerMutate(data, size, max_size);
    const size_t rest = size - 20 - json_len;  // the binary chunk, as it is
    if (max_size < 20 + rest + 16) return LLVMFuzzerMutate(data, size, max_size);
    std::vector<uint8_t> json(data + 20, data + 20 + json_len);
    json.resize(max_size - 20 - rest);
    size_t n = nt_fuzz::mutate_json(json.data(), json_len, json.size() - 3, seed / 4,
                                    nt_fuzz::gltf_vocabulary(), true);
    while (n % 4) json[n++] = ' ';  // chunks are 4-byte aligned, JSON padded with spaces
    std::memmove(data + 20 + n, data + 20 + json_len, rest);
    std::memcpy(data + 20, json.data(), n);
    put32(data + 8, uint32_t(20 + n + rest));
    put32(data + 12, uint32_t(n));
    return 20 + n + rest;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static const nt_fuzz::TempFile file(".glb");
    const std::string& path = file.path();
    nt_fuzz::write_file(path, data, size);
    nt_fuzz::load_and_build(path);
    return 0;
}
