// libntraycer_exr.so: .exr files through the OpenEXR library itself (see image_module.h). Its
// ten shared libraries load in milliseconds, where OpenImageIO's load would take CPU time from
// the render it is preloaded beside.
#include <ImfChannelList.h>
#include <ImfCompressionAttribute.h>
#include <ImfFloatAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfIO.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfOutputFile.h>
#include <ImfStringAttribute.h>
#include <ImfThreading.h>

#include <algorithm>
#include <cstdio>
#include <exception>
#include <mutex>
#include <thread>

#include "ntraycer/io/image_module.h"

namespace {

using ntraycer::ImageAttr;
using ntraycer::ImageData;

/// OpenEXR compresses and decompresses lines on a thread pool (as OpenImageIO set it up).
void start_threads() {
    static std::once_flag once;
    std::call_once(once, [] {
        Imf::setGlobalThreadCount(int(std::max(1u, std::thread::hardware_concurrency())));
    });
}

bool compression_from_name(const std::string& s, Imf::Compression& c) {
    static const std::pair<const char*, Imf::Compression> names[] = {
        {"none", Imf::NO_COMPRESSION},   {"rle", Imf::RLE_COMPRESSION},
        {"zips", Imf::ZIPS_COMPRESSION}, {"zip", Imf::ZIP_COMPRESSION},
        {"piz", Imf::PIZ_COMPRESSION},   {"pxr24", Imf::PXR24_COMPRESSION},
        {"b44", Imf::B44_COMPRESSION},   {"b44a", Imf::B44A_COMPRESSION},
        {"dwaa", Imf::DWAA_COMPRESSION}, {"dwab", Imf::DWAB_COMPRESSION}};
    for (const auto& [n, v] : names)
        if (s == n) {
            c = v;
            return true;
        }
    return false;
}

/// Float slices for interleaved pixels `data` of a width-wide data window starting at (x, y),
/// one per name in order. The frame buffer's base is the address of pixel (0, 0), outside the
/// data when the window does not start at the origin (OpenEXR's convention).
Imf::FrameBuffer frame_buffer(char* data, int x, int y, int width,
                              const std::vector<std::string>& names) {
    const size_t xs = sizeof(float) * names.size(), ys = xs * size_t(width);
    char* base = data - ptrdiff_t(x) * ptrdiff_t(xs) - ptrdiff_t(y) * ptrdiff_t(ys);
    Imf::FrameBuffer fb;
    for (size_t c = 0; c < names.size(); ++c)
        fb.insert(names[c], Imf::Slice(Imf::FLOAT, base + sizeof(float) * c, xs, ys));
    return fb;
}

/// An OpenEXR output stream into memory (the caller writes the file and checks every step).
class MemoryStream : public Imf::OStream {
public:
    explicit MemoryStream(std::vector<unsigned char>& bytes)
        : Imf::OStream("(memory)"), bytes_(bytes) {}
    void write(const char c[], int n) override {
        if (pos_ + size_t(n) > bytes_.size()) bytes_.resize(pos_ + size_t(n));
        std::copy(c, c + n, bytes_.begin() + std::ptrdiff_t(pos_));
        pos_ += size_t(n);
    }
    uint64_t tellp() override { return pos_; }
    void seekp(uint64_t pos) override { pos_ = size_t(pos); }

private:
    std::vector<unsigned char>& bytes_;
    size_t pos_ = 0;
};

std::string write(const std::string&, const ImageData& img, std::vector<unsigned char>& bytes) {
    if (img.uint8) return "OpenEXR files are written from float pixels";
    if (img.width <= 0 || img.height <= 0 || img.channels <= 0 || img.depth != 1)
        return "cannot write an empty or volume image as OpenEXR";
    try {
        start_threads();
        const Imath::Box2i data(Imath::V2i(img.x, img.y),
                                Imath::V2i(img.x + img.width - 1, img.y + img.height - 1));
        const Imath::Box2i display =
            img.full_width > 0 ? Imath::Box2i(Imath::V2i(img.full_x, img.full_y),
                                              Imath::V2i(img.full_x + img.full_width - 1,
                                                         img.full_y + img.full_height - 1))
                               : data;
        Imf::Header h(display, data);
        h.compression() = Imf::ZIP_COMPRESSION;
        for (const ImageAttr& a : img.attrs) {
            if (a.name == "compression") {
                if (a.kind != ImageAttr::String || !compression_from_name(a.s, h.compression()))
                    return "unknown OpenEXR compression \"" + a.s + "\"";
            } else if (a.name.rfind("oiio:", 0) == 0) {
                continue;  // OpenImageIO's own hints (colour space), not file attributes
            } else if (a.kind == ImageAttr::Int) {
                h.insert(a.name, Imf::IntAttribute(a.i));
            } else if (a.kind == ImageAttr::Float) {
                h.insert(a.name, Imf::FloatAttribute(a.f));
            } else {
                h.insert(a.name, Imf::StringAttribute(a.s));
            }
        }
        static const char* const rgba[] = {"R", "G", "B", "A"};
        std::vector<std::string> names = img.channel_names;
        for (int c = int(names.size()); c < img.channels; ++c)
            names.push_back(c < 4 && img.channels <= 4 ? rgba[c] : "channel" + std::to_string(c));
        if (img.f32.size() < size_t(img.width) * size_t(img.height) * size_t(img.channels))
            return "too few pixel values";
        names.resize(size_t(img.channels));
        for (const std::string& n : names) h.channels().insert(n, Imf::Channel(Imf::FLOAT));
        bytes.clear();
        MemoryStream stream(bytes);
        {
            // The line offset table is written when the file object is destroyed.
            Imf::OutputFile out(stream, h);
            // OpenEXR only reads through an output frame buffer's slices.
            out.setFrameBuffer(
                frame_buffer(reinterpret_cast<char*>(const_cast<float*>(img.f32.data())), img.x,
                             img.y, img.width, names));
            out.writePixels(img.height);
        }
        return std::string();
    } catch (const std::exception& e) {
        return std::string("cannot write OpenEXR: ") + e.what();
    }
}

std::string read(const std::string& path, bool, double max_values, ImageData& out) {
    try {
        start_threads();
        Imf::InputFile in(path.c_str());
        const Imf::Header& h = in.header();
        const Imath::Box2i dw = h.dataWindow(), disp = h.displayWindow();
        out = ImageData();
        const double w = double(dw.max.x) - dw.min.x + 1, hh = double(dw.max.y) - dw.min.y + 1;
        // R, G, B, A first (as OpenImageIO orders them), then the others in the file's order.
        std::vector<std::string> names;
        for (const char* n : {"R", "G", "B", "A"})
            if (h.channels().findChannel(n)) names.push_back(n);
        bool all_float = true;
        for (auto it = h.channels().begin(); it != h.channels().end(); ++it) {
            const std::string n = it.name();
            if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
            all_float = all_float && it.channel().type != Imf::UINT;
        }
        if (!(w > 0 && hh > 0) || names.empty() || names.size() > 64 ||
            w * hh * double(names.size()) > max_values) {
            char msg[160];
            std::snprintf(msg, sizeof msg, "unsupported image size %.0fx%.0f with %zu channels", w,
                          hh, names.size());
            return msg;
        }
        out.width = int(w);
        out.height = int(hh);
        out.channels = int(names.size());
        out.x = dw.min.x;
        out.y = dw.min.y;
        out.full_x = disp.min.x;
        out.full_y = disp.min.y;
        out.full_width = disp.max.x - disp.min.x + 1;
        out.full_height = disp.max.y - disp.min.y + 1;
        out.file_uint8 = false;
        out.file_float = all_float;
        out.channel_names = names;
        for (auto it = h.begin(); it != h.end(); ++it) {
            const Imf::Attribute& a = it.attribute();
            if (auto* i = dynamic_cast<const Imf::IntAttribute*>(&a))
                out.set(it.name(), i->value());
            else if (auto* f = dynamic_cast<const Imf::FloatAttribute*>(&a))
                out.set(it.name(), f->value());
            else if (auto* s = dynamic_cast<const Imf::StringAttribute*>(&a))
                out.set(it.name(), s->value());
        }
        out.f32.assign(size_t(out.width) * size_t(out.height) * names.size(), 0.f);
        in.setFrameBuffer(
            frame_buffer(reinterpret_cast<char*>(out.f32.data()), out.x, out.y, out.width, names));
        in.readPixels(dw.min.y, dw.max.y);
        return std::string();
    } catch (const std::exception& e) {
        return e.what();
    }
}

const ntraycer::ImageModule kModule = {ntraycer::kImageModuleAbi, write, read};

}  // namespace

extern "C" __attribute__((visibility("default"))) const ntraycer::ImageModule*
ntraycer_image_module() {
    return &kModule;
}
