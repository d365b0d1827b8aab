// libFuzzer target: arbitrary bytes as a .obj file, through the CLI's load path.
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static const nt_fuzz::TempFile file(".obj");
    const std::string& path = file.path();
    nt_fuzz::write_file(path, data, size);
    nt_fuzz::load_and_build(path);
    return 0;
}
