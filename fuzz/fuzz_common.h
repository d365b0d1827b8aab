#pragma once
// Shared by the fuzz targets: write the input where the CLI would read a file from, then run
// the CLI's own path (parse -> load -> flatten with BVH) and accept only ntraycer's own errors.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "ntraycer/core/error.h"
#include "ntraycer/io/scene_json.h"
#include "ntraycer/io/scene_load.h"
#include "ntraycer/scene/render_scene.h"

namespace nt_fuzz {

/// A per-process temporary file with the given extension (in TMPDIR or /tmp), removed when the
/// process exits normally (a run that crashes leaves it, with the input that crashed it). Each
/// target holds one in a static, so its destructor runs at exit.
class TempFile {
public:
    explicit TempFile(const char* ext) {
        const char* dir = std::getenv("TMPDIR");
        path_ = std::string(dir && *dir ? dir : "/tmp") + "/ntraycer-fuzz-" +
                std::to_string(getpid()) + ext;
    }
    TempFile(const TempFile&) = delete;
    TempFile& operator=(const TempFile&) = delete;
    ~TempFile() { std::remove(path_.c_str()); }
    const std::string& path() const { return path_; }

private:
    std::string path_;
};

inline void write_file(const std::string& path, const uint8_t* data, size_t size) {
    std::ofstream(path, std::ios::binary)
        .write(reinterpret_cast<const char*>(data), std::streamsize(size));
}

/// Loads and flattens; SceneError / IoError are the expected outcome of bad input. Limits
/// keep the fuzzer from spending its time on legitimately huge scenes.
inline void load_and_build(const std::string& path) {
    try {
        ntraycer::SceneDesc desc =
            ntraycer::load_scene_file(path, {.max_file_bytes = 64.0 * 1024 * 1024});
        if (ntraycer::RenderScene::estimate_build_bytes(desc) > 256.0 * 1024 * 1024) return;
        ntraycer::RenderScene scene = ntraycer::RenderScene::build(desc);
        (void)scene;
    } catch (const ntraycer::SceneError&) {
    } catch (const ntraycer::IoError&) {
    }
}

}  // namespace nt_fuzz
