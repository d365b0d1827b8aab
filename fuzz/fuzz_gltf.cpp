// libFuzzer target: a .gltf file through the CLI's load path, mutated both as bytes and as JSON
// structure with glTF's keys (json_mutator.h), including shared children and cycles in the node
// graph.
#include "fuzz_common.h"
#include "gltf_vocabulary.h"

#ifndef NT_FUZZ_BYTES_ONLY  // defined to measure what the structure-aware mutator adds
extern "C" size_t LLVMFuzzerCustomMutator(uint8_t* data, size_t size, size_t max_size,
                                          unsigned int seed) {
    return nt_fuzz::mutate_json(data, size, max_size, seed, nt_fuzz::gltf_vocabulary(), true);
}
#endif

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static const nt_fuzz::TempFile file(".gltf");
    const std::string& path = file.path();
    nt_fuzz::write_file(path, data, size);
    nt_fuzz::load_and_build(path);
    return 0;
}
