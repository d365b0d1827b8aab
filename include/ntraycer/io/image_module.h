#pragma once
/// Image files through OpenImageIO (and .exr through OpenEXR), loaded on demand.
///
/// Debian's OpenImageIO brings over 260 shared libraries (OpenCV, FFmpeg, LibRaw, ...) whose
/// loading and symbol binding would add a noticeable delay to every process start. So the
/// renderer does not link OpenImageIO: the few calls it makes live in a small
/// module, libntraycer_oiio.so, next to the executable, loaded by dlopen the first time an image
/// is read or written, or in the background (preload) as soon as a command knows it will need
/// one, while it parses, loads and builds the scene. Commands that write no image (plan,
/// inspect, renders to .pfm) never load it. Only plain data crosses the boundary; the module
/// reports errors as strings and throws nothing.
#include <string>
#include <vector>

namespace ntraycer {

/// A scalar metadata attribute.
struct ImageAttr {
    enum Kind { Int, Float, String };
    std::string name;
    Kind kind = String;
    int i = 0;
    float f = 0.f;
    std::string s;
};

/// An image with its windows, channels and metadata; pixels interleaved, rows from the top.
struct ImageData {
    int width = 0, height = 0, channels = 0, depth = 1;
    int x = 0, y = 0;                                             ///< data window origin
    int full_x = 0, full_y = 0, full_width = 0, full_height = 0;  ///< display window (0: = data)
    bool file_uint8 = false;                 ///< read: the file stores 8-bit values
    bool file_float = true;                  ///< read: the file stores floating-point values
    bool uint8 = false;                      ///< pixels are in u8 (else in f32)
    std::vector<std::string> channel_names;  ///< empty: the writer's default names
    std::vector<float> f32;
    std::vector<unsigned char> u8;
    std::vector<ImageAttr> attrs;  ///< metadata (read: the int, float and string ones)

    void set(const std::string& name, int v) {
        attrs.push_back({name, ImageAttr::Int, v, 0.f, {}});
    }
    void set(const std::string& name, float v) {
        attrs.push_back({name, ImageAttr::Float, 0, v, {}});
    }
    void set(const std::string& name, const std::string& v) {
        attrs.push_back({name, ImageAttr::String, 0, 0.f, v});
    }
    const ImageAttr* find(const std::string& name) const {
        for (const auto& a : attrs)
            if (a.name == name) return &a;
        return nullptr;
    }
    int get_int(const std::string& name, int def) const {
        const ImageAttr* a = find(name);
        return a && a->kind == ImageAttr::Int ? a->i : def;
    }
    float get_float(const std::string& name, float def) const {
        const ImageAttr* a = find(name);
        return !a                            ? def
               : a->kind == ImageAttr::Float ? a->f
               : a->kind == ImageAttr::Int   ? float(a->i)
                                             : def;
    }
    std::string get_string(const std::string& name) const {
        const ImageAttr* a = find(name);
        return a && a->kind == ImageAttr::String ? a->s : std::string();
    }
    /// Index of a named channel, or -1.
    int channel_index(const std::string& name) const {
        for (size_t k = 0; k < channel_names.size(); ++k)
            if (channel_names[k] == name) return int(k);
        return -1;
    }
};

/// The module's entry points. Each returns "" on success, else the reason.
struct ImageModule {
    int abi = 0;  ///< kImageModuleAbi of the module
    /// Encodes img in the format that `format_path`'s extension names into `bytes` (in
    /// memory: the caller writes the file and checks every step, which the image libraries'
    /// own file writers do not do on a full disk).
    std::string (*write)(const std::string& format_path, const ImageData& img,
                         std::vector<unsigned char>& bytes);
    /// Reads path into out: windows, channels, metadata, and pixels (as u8 when the file is
    /// 8-bit and want_u8 is set, else as f32). Refuses, before allocating, images of more than
    /// max_values values (pixels x channels) or more than 64 channels.
    std::string (*read)(const std::string& path, bool want_u8, double max_values, ImageData& out);
};
inline constexpr int kImageModuleAbi = 2;

/// The module that reads and writes `path`, by its extension ("x.exr", not ".exr"):
/// libntraycer_exr.so (the OpenEXR library, 10 shared libraries) for .exr, libntraycer_oiio.so
/// (OpenImageIO) for the rest.
/// Starts loading it on a background thread (no effect once started). If it is not beside the
/// executable, loads it now and throws IoError if that fails.
void preload_image_module(const std::string& path);
/// Throws IoError now if path's module cannot be loaded (cheap when it is beside the
/// executable), so a command that will need it fails before it does any work.
void check_image_module(const std::string& path);
/// Path's loaded module (waits for a preload in progress). Throws IoError if it cannot be loaded.
const ImageModule& image_module(const std::string& path);
/// Waits for loads still in progress (joins their threads); main calls it before returning. A
/// process that ended while a preload was still in dlopen crashed in the libraries' constructors
/// as exit tore the process down (a merge to .png refused early: 3 of 30 runs ended in SIGSEGV
/// or SIGABRT).
void finish_image_module_loads();

}  // namespace ntraycer
