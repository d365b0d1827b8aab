// libFuzzer target: a .json scene file through the CLI's load path, mutated both as bytes and
// as JSON structure with the scene schema's keys and enum values (json_mutator.h).
#include <fstream>

#include "fuzz_common.h"
#include "json_mutator.h"

namespace {

[[maybe_unused]] nt_fuzz::Vocabulary& vocabulary() {
    static nt_fuzz::Vocabulary v = [] {
        nt_fuzz::Vocabulary out;
        std::ifstream in(NT_SOURCE_DIR "/schemas/scene.schema.json");
        nt_fuzz::collect_schema(nlohmann::json::parse(in, nullptr, false), out);
        return out;
    }();
    return v;
}

}  // namespace

#ifndef NT_FUZZ_BYTES_ONLY  // defined to measure what the structure-aware mutator adds
extern "C" size_t LLVMFuzzerCustomMutator(uint8_t* data, size_t size, size_t max_size,
                                          unsigned int seed) {
    return nt_fuzz::mutate_json(data, size, max_size, seed, vocabulary(), false);
}
#endif

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static const nt_fuzz::TempFile file(".json");
    const std::string& path = file.path();
    nt_fuzz::write_file(path, data, size);
    nt_fuzz::load_and_build(path);
    return 0;
}
