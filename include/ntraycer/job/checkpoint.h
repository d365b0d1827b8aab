#pragma once
/// Checkpoints: the exact accumulated state of a film (double sums), written atomically, so a
/// render can resume after a Ctrl-C, a crash or a killed job and end bit-identical to an
/// uninterrupted one. The file records what it belongs to; resuming a different scene or
/// different settings is refused.
#include <string>

#include "ntraycer/render/film.h"

namespace ntraycer {

/// What a checkpoint belongs to.
struct CheckpointInfo {
    std::string version;     ///< ntraycer version that wrote it
    std::string scene_hash;  ///< hash of the scene file and every file it references
    std::string settings;    ///< render_settings_key() of the render
    int image_width = 0;     ///< full image size
    int image_height = 0;    ///< full image size
    bool first_hit = false;  ///< the film holds first-hit layers (--aov); set by read_checkpoint
};

/// Writes film + info to `path` atomically. Throws IoError.
void write_checkpoint(const std::string& path, const Film& film, const CheckpointInfo& info);
/// Reads a checkpoint; every size and count is checked against the file before use. Throws
/// IoError naming the file and what is wrong.
Film read_checkpoint(const std::string& path, CheckpointInfo& info);

}  // namespace ntraycer
