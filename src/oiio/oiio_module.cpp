// libntraycer_oiio.so: the renderer's only code that calls OpenImageIO (see image_module.h).
#include <OpenImageIO/imageio.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "ntraycer/io/image_module.h"

namespace {

using ntraycer::ImageAttr;
using ntraycer::ImageData;

/// A file in memory (memfd) with a path the image writers can open as a regular file: the
/// writer sees a file it can seek in and read back (libtiff rereads the directory it wrote;
/// through OpenImageIO's IOVecOutput proxy, TIFF files with several text tags came out without
/// a readable directory), and a full disk cannot touch it. Closed by the destructor.
struct MemoryFile {
    int fd = -1;
    MemoryFile() : fd(memfd_create("ntraycer-image", MFD_CLOEXEC)) {}
    ~MemoryFile() {
        if (fd >= 0) ::close(fd);
    }
    std::string path() const { return "/proc/self/fd/" + std::to_string(fd); }
    /// The whole file, or false on a read error.
    bool read_all(std::vector<unsigned char>& bytes) const {
        struct stat st {};
        if (::fstat(fd, &st) != 0) return false;
        bytes.resize(size_t(st.st_size));
        size_t got = 0;
        while (got < bytes.size()) {
            const ssize_t n = ::pread(fd, bytes.data() + got, bytes.size() - got, off_t(got));
            if (n <= 0) return false;
            got += size_t(n);
        }
        return true;
    }
};

std::string write(const std::string& format_path, const ImageData& img,
                  std::vector<unsigned char>& bytes) {
    auto out = OIIO::ImageOutput::create(format_path);
    if (!out) return "no image writer for this format: " + OIIO::geterror();
    MemoryFile memory;
    if (memory.fd < 0)
        return std::string("cannot create a file in memory: ") + std::strerror(errno);
    const OIIO::TypeDesc type = img.uint8 ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::FLOAT;
    OIIO::ImageSpec spec(img.width, img.height, img.channels, type);
    if (!img.channel_names.empty()) spec.channelnames = img.channel_names;
    spec.x = img.x;
    spec.y = img.y;
    if (img.full_width > 0) {
        spec.full_x = img.full_x;
        spec.full_y = img.full_y;
        spec.full_width = img.full_width;
        spec.full_height = img.full_height;
    }
    for (const ImageAttr& a : img.attrs) {
        if (a.kind == ImageAttr::Int)
            spec.attribute(a.name, a.i);
        else if (a.kind == ImageAttr::Float)
            spec.attribute(a.name, a.f);
        else
            spec.attribute(a.name, a.s);
    }
    bool ok = out->open(memory.path(), spec);
    if (ok)
        ok = out->write_image(type, img.uint8 ? static_cast<const void*>(img.u8.data())
                                              : static_cast<const void*>(img.f32.data()));
    ok = out->close() && ok;
    if (!ok) return "cannot write image: " + out->geterror();
    if (!memory.read_all(bytes)) return "cannot read back the encoded image";
    return {};
}

std::string read(const std::string& path, bool want_u8, double max_values, ImageData& out) {
    auto in = OIIO::ImageInput::open(path);
    if (!in) {
        std::string e = OIIO::geterror();
        return e.empty() ? std::string("not a readable image") : e;
    }
    const OIIO::ImageSpec& spec = in->spec();
    out = ImageData();
    out.width = spec.width;
    out.height = spec.height;
    out.channels = spec.nchannels;
    out.depth = spec.depth;
    out.x = spec.x;
    out.y = spec.y;
    out.full_x = spec.full_x;
    out.full_y = spec.full_y;
    out.full_width = spec.full_width;
    out.full_height = spec.full_height;
    out.file_uint8 = spec.format == OIIO::TypeDesc::UINT8;
    out.file_float = spec.format.is_floating_point();
    out.channel_names = spec.channelnames;
    for (const OIIO::ParamValue& p : spec.extra_attribs) {
        if (p.nvalues() != 1) continue;
        if (p.type() == OIIO::TypeDesc::INT)
            out.set(p.name().string(), p.get_int());
        else if (p.type() == OIIO::TypeDesc::FLOAT)
            out.set(p.name().string(), p.get_float());
        else if (p.type() == OIIO::TypeDesc::STRING)
            out.set(p.name().string(), p.get_string());
    }
    if (spec.width <= 0 || spec.height <= 0 || spec.depth <= 0 || spec.nchannels <= 0 ||
        spec.nchannels > 64 ||
        double(spec.width) * spec.height * spec.depth * spec.nchannels > max_values) {
        char msg[160];
        std::snprintf(msg, sizeof msg, "unsupported image size %dx%dx%d with %d channels",
                      spec.width, spec.height, spec.depth, spec.nchannels);
        return msg;
    }
    const size_t n =
        size_t(spec.width) * size_t(spec.height) * size_t(spec.depth) * size_t(spec.nchannels);
    bool ok;
    if (want_u8 && out.file_uint8) {
        out.uint8 = true;
        out.u8.resize(n);
        ok = in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::UINT8, out.u8.data());
    } else {
        out.f32.resize(n);
        ok = in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, out.f32.data());
    }
    if (ok) return std::string();
    std::string e = in->geterror();
    return e.empty() ? std::string("cannot read its pixels") : e;
}

const ntraycer::ImageModule kModule = {ntraycer::kImageModuleAbi, write, read};

}  // namespace

extern "C" __attribute__((visibility("default"))) const ntraycer::ImageModule*
ntraycer_image_module() {
    return &kModule;
}
