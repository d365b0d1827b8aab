// glTF 2.0 import on tinygltf: node hierarchy, meshes (instanced by sharing MeshData),
// cameras, materials mapped onto the four ntraycer materials, textures, punctual lights.
// Every count, offset and index read from the file is checked before use.
#include <meshoptimizer.h>
#include <tiny_gltf.h>

#include <cstring>
#include <filesystem>
#include <functional>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "ntraycer/core/error.h"
#include "ntraycer/io/draco_mesh.h"
#include "ntraycer/io/file_ext.h"
#include "ntraycer/io/import.h"
#include "ntraycer/io/input_file.h"
#include "ntraycer/io/json_reader.h"
#include "ntraycer/io/material_mapping.h"
#include "ntraycer/io/tangents.h"
#include "ntraycer/io/texture_file.h"
#include "ntraycer/scene/render_scene.h"

namespace ntraycer {

namespace {

/// Extensions we read; everything else in extensionsRequired is an error.
const std::map<std::string, std::string> kHonoured = {
    {"KHR_materials_emissive_strength", "honoured"},
    {"KHR_materials_transmission", "honoured (refracting, as Blender renders it)"},
    {"KHR_materials_ior", "honoured"},
    {"KHR_draco_mesh_compression", "honoured (decoded by libdraco)"},
    {"EXT_meshopt_compression", "honoured (decoded by libmeshoptimizer)"},
    {"KHR_mesh_quantization",
     "honoured (integer positions, normals, tangents, texture coordinates)"},
    {"KHR_materials_volume",
     "honoured (Beer-Lambert attenuation where thicknessFactor > 0; thicknessTexture ignored)"},
    {"KHR_materials_specular", "honoured"},
    {"KHR_materials_clearcoat",
     "honoured (clearcoatNormalTexture approximated by the base normal)"},
    {"KHR_materials_unlit", "honoured (camera rays see the base colour; it lights nothing)"},
    {"KHR_materials_pbrSpecularGlossiness", "approximated (converted to metallic-roughness)"},
    {"KHR_texture_transform", "honoured"},
    {"KHR_lights_punctual", "approximated (point and spot lights become small emissive spheres)"},
};

/// True for a URI with a scheme such as https://, which names something on the network.
bool is_network_uri(const std::string& s) {
    size_t p = s.find("://");
    if (p == std::string::npos) return false;
    // the scheme is the run of letters before "://" (the joined path may have a folder prefix)
    size_t b = p;
    while (b > 0 && std::isalpha((unsigned char)s[b - 1])) --b;
    return b < p;
}

/// File access for tinygltf: records every file read, refuses network URIs (a render never
/// downloads) and files larger than the memory limit.
struct FileAccess {
    std::vector<std::string> files;
    std::string refused;                ///< the first network URI seen
    std::string folder;                 ///< the first buffer or image path that names a folder
    std::vector<std::string> refusals;  ///< why files were not read (an image's: a warning)
    double max_bytes = 0;
    static bool exists(const std::string& f, void* u) {
        auto* self = static_cast<FileAccess*>(u);
        if (is_network_uri(f)) {
            if (self->refused.empty()) self->refused = f;
            return false;
        }
        // A directory is no buffer or image: a URI that decodes to nothing (an invalid
        // %-escape) names the model's folder ("./"), which tinygltf opened and sized as -1
        // bytes (found by fuzzing: an allocation of 2^63 bytes).
        std::error_code ec;
        const auto st = std::filesystem::status(f, ec);
        if (std::filesystem::is_directory(st)) {
            // (as the file system sees it: up to a NUL that a bad escape may have decoded to)
            if (self->folder.empty()) self->folder = f.substr(0, f.find('\0'));
            return false;
        }
        // Anything else that exists is "found", so that read() refuses it with its reason
        // (a FIFO or device: not a regular file) instead of "file not found".
        return std::filesystem::exists(st);
    }
    static std::string expand(const std::string& f, void*) { return f; }
    static bool read(std::vector<unsigned char>* out, std::string* err, const std::string& f,
                     void* u) {
        auto* self = static_cast<FileAccess*>(u);
        if (is_network_uri(f)) {
            if (self->refused.empty()) self->refused = f;
            if (err) *err += "refused network URI " + f + "\n";
            return false;
        }
        // Only a regular file within the limit is read (a FIFO or device would never end).
        try {
            const std::string bytes = read_input_file(f, "glTF buffer or image", self->max_bytes);
            out->assign(bytes.begin(), bytes.end());
        } catch (const IoError& e) {
            if (err) *err += std::string(e.what()) + "\n";
            self->refusals.push_back(e.what());
            return false;
        }
        self->files.push_back(f);
        return true;
    }
    static bool write(std::string*, const std::string&, const std::vector<unsigned char>&, void*) {
        return false;
    }
};

class GltfImporter {
public:
    GltfImporter(std::string path, const ImportOptions& opt) : path_(std::move(path)), opt_(opt) {
        out_.report.file = path_;
    }

    ImportedModel run() {
        load_file();
        check_extensions();
        decode_meshopt_views();
        traverse_scene();
        report_features();
        return std::move(out_);
    }

private:
    [[noreturn]] void fail(const std::string& where, const std::string& what) const {
        throw SceneError(path_ + ": " + where + ": " + what);
    }
    void warn(const std::string& w) { out_.report.warnings.push_back(w); }

    void load_file() {
        namespace fs = std::filesystem;
        tinygltf::TinyGLTF loader;
        FileAccess access;
        access.max_bytes = opt_.max_file_bytes;
        loader.SetFsCallbacks({&FileAccess::exists, &FileAccess::expand, &FileAccess::read,
                               &FileAccess::write, &access});
        loader.SetImageLoader(&GltfImporter::load_image_data, this);
        // The file is read here (a regular file within the limit) and its JSON's nesting
        // checked before tinygltf parses it: its parser recurses once per level.
        const std::string bytes = read_input_file(path_, "model file", opt_.max_file_bytes);
        if (bytes.size() > 0xFFFFFFF0u)
            throw SceneError(path_ + ": the file has " + std::to_string(bytes.size()) +
                             " bytes; glTF files of 4 GiB or more cannot be read");
        const bool binary = lower_extension(path_) == ".glb";
        const std::string base_dir = fs::path(path_).parent_path().string();
        if (binary) {
            // GLB: a 12-byte header, then chunks of (length, type, data); the first is JSON.
            uint32_t json_len = 0;
            if (bytes.size() >= 20) std::memcpy(&json_len, bytes.data() + 12, 4);
            if (bytes.size() >= 20 && json_len <= bytes.size() - 20)
                check_json_memory(scan_json(bytes.data() + 20, json_len, path_ + " (JSON chunk)"),
                                  path_);
        } else {
            check_json_memory(scan_json(bytes.data(), bytes.size(), path_), path_);
        }
        std::string err, warn_s;
        auto load = [&](const std::string& text) {
            err.clear();
            warn_s.clear();
            model_ = tinygltf::Model();
            const auto* data = reinterpret_cast<const unsigned char*>(text.data());
            const auto size = static_cast<unsigned int>(text.size());
            // tinygltf throws on some malformed files (std::out_of_range from a GLB whose
            // buffers do not match its chunks): a failed load like any other, not an internal
            // error.
            try {
                return binary ? loader.LoadBinaryFromMemory(&model_, &err, &warn_s, data, size,
                                                            base_dir)
                              : loader.LoadASCIIFromString(&model_, &err, &warn_s, text.data(),
                                                           size, base_dir);
            } catch (const std::bad_alloc&) {
                throw;
            } catch (const std::exception& e) {
                err = std::string("the file is malformed (") + e.what() + ")";
                return false;
            }
        };
        bool ok = load(bytes);
        // Draco primitives' accessors have no bufferView (the data is in the extension's), which
        // tinygltf refuses for indices: give those accessors the Draco bufferView (never read
        // through them: the primitive is decoded from the extension) and load again.
        if (!ok) {
            const std::string patched = with_draco_index_views(bytes, binary);
            if (!patched.empty()) {
                access.folder.clear();
                access.refusals.clear();
                access.files.clear();
                ok = load(patched);
            }
        }
        if (!warn_s.empty()) {
            // Images that did not load are reported where a material uses them (decode_image),
            // with the material and the outcome; tinygltf's own lines for them are dropped.
            std::istringstream ws(warn_s);
            for (std::string line; std::getline(ws, line);)
                if (!line.empty() && line.rfind("File not found : ", 0) != 0 &&
                    line.rfind("Failed to load external 'uri' for image", 0) != 0)
                    warn(line);
        }
        if (ok)
            for (const auto& r : access.refusals) warn(r);
        out_.report.files.push_back(path_);
        for (const auto& f : access.files)
            if (f != path_) out_.report.files.push_back(f);
        if (!access.refused.empty()) {
            std::string uri = access.refused;
            size_t p = uri.find("://");
            size_t b = p;
            while (b > 0 && std::isalpha((unsigned char)uri[b - 1])) --b;
            throw SceneError(path_ + ": a buffer or image URI points at the network (\"" +
                             uri.substr(b) +
                             "\"); ntraycer never downloads: save the file next to the model "
                             "and use a relative URI");
        }
        if (!ok && !access.folder.empty())
            throw SceneError(path_ + ": a buffer or image URI names a folder (\"" + access.folder +
                             "\"), not a file: expected a file name (with any %-escapes valid, "
                             "such as %20 for a space)");
        if (!ok) {
            // A file that requires an extension ntraycer does not read (Draco or meshopt
            // compression) can fail in tinygltf before check_extensions() sees it (an accessor
            // without a bufferView): say what the file requires, not what tinygltf tripped on.
            size_t json_at = 0;
            const nlohmann::json doc =
                nlohmann::json::parse(json_text(bytes, binary, json_at), nullptr, false);
            if (doc.is_object() && doc.contains("extensionsRequired") &&
                doc["extensionsRequired"].is_array())
                for (const auto& e : doc["extensionsRequired"])
                    if (e.is_string() && !kHonoured.count(e.get<std::string>()))
                        fail("extensionsRequired", unhonoured(e.get<std::string>()));
            while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
            throw SceneError(path_ +
                             ": cannot load glTF: " + (err.empty() ? "unknown error" : err));
        }
    }

    /// The JSON of a .gltf, or of a .glb's first chunk, with its offset in the file ("" if the
    /// container is not readable).
    static std::string_view json_text(const std::string& bytes, bool binary, size_t& at) {
        at = 0;
        if (!binary) return bytes;
        if (bytes.size() < 20) return {};
        uint32_t len = 0;
        std::memcpy(&len, bytes.data() + 12, 4);
        if (len > bytes.size() - 20) return {};
        at = 20;
        return std::string_view(bytes).substr(20, len);
    }

    /// The file with every Draco primitive's indices accessor given the primitive's Draco
    /// bufferView where it has none, or "" when there is nothing to change.
    /// Also, EXT_meshopt_compression's fallback buffers (no uri, no data: the bufferViews on
    /// them are decoded later) become data URIs of 4 zero bytes, which tinygltf takes as they
    /// are (it reads a GLB buffer without uri as the binary chunk, and a .gltf's as a file);
    /// their byteLength is kept in fallback_lengths_.
    std::string with_draco_index_views(const std::string& bytes, bool binary) {
        size_t at = 0;
        const std::string_view text = json_text(bytes, binary, at);
        nlohmann::json doc = nlohmann::json::parse(text, nullptr, false);
        if (!doc.is_object()) return {};
        bool changed = false;
        if (doc.contains("buffers") && doc["buffers"].is_array())
            for (size_t b = 0; b < doc["buffers"].size(); ++b) {
                auto& buf = doc["buffers"][b];
                if (!buf.is_object() || buf.contains("uri") || !buf.contains("extensions") ||
                    !buf["extensions"].is_object() ||
                    !buf["extensions"].contains("EXT_meshopt_compression"))
                    continue;
                if (buf.contains("byteLength") && buf["byteLength"].is_number_unsigned())
                    fallback_lengths_[b] = buf["byteLength"].get<size_t>();
                buf["uri"] = "data:application/octet-stream;base64,AAAAAA==";  // 4 zero bytes
                buf["byteLength"] = 4;
                changed = true;
            }
        if (!doc.contains("meshes") || !doc["meshes"].is_array() || !doc.contains("accessors") ||
            !doc["accessors"].is_array())
            return changed ? repack(doc, bytes, binary, at, text.size()) : std::string();
        auto& accessors = doc["accessors"];
        for (auto& mesh : doc["meshes"]) {
            if (!mesh.is_object() || !mesh.contains("primitives") || !mesh["primitives"].is_array())
                continue;
            for (auto& pr : mesh["primitives"]) {
                if (!pr.is_object() || !pr.contains("extensions") || !pr["extensions"].is_object())
                    continue;
                const auto& ext = pr["extensions"];
                if (!ext.contains("KHR_draco_mesh_compression")) continue;
                const auto& draco = ext["KHR_draco_mesh_compression"];
                if (!draco.is_object() || !draco.contains("bufferView") ||
                    !draco["bufferView"].is_number_integer() || !pr.contains("indices") ||
                    !pr["indices"].is_number_unsigned())
                    continue;
                const size_t i = pr["indices"].get<size_t>();
                if (i < accessors.size() && accessors[i].is_object() &&
                    !accessors[i].contains("bufferView")) {
                    accessors[i]["bufferView"] = draco["bufferView"];
                    changed = true;
                }
            }
        }
        if (!changed) return {};
        return repack(doc, bytes, binary, at, text.size());
    }

    /// The file with its JSON (at `at`, `size` bytes) replaced by doc.
    static std::string repack(const nlohmann::json& doc, const std::string& bytes, bool binary,
                              size_t at, size_t size) {
        std::string json = doc.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
        if (!binary) return json;
        while (json.size() % 4) json += ' ';
        const std::string_view rest = std::string_view(bytes).substr(at + size);
        std::string out = bytes.substr(0, 12);
        const uint32_t total = uint32_t(12 + 8 + json.size() + rest.size());
        const uint32_t json_len = uint32_t(json.size());
        std::memcpy(out.data() + 8, &total, 4);
        out.append(reinterpret_cast<const char*>(&json_len), 4);
        out += "JSON";
        out += json;
        out.append(rest);
        return out;
    }

    /// EXT_meshopt_compression: every bufferView with the extension is decoded (through
    /// libmeshoptimizer) from the extension's compressed bytes into the bytes of its own
    /// buffer (the file's fallback buffer, which holds no data), before any accessor is read.
    void decode_meshopt_views() {
        for (size_t vi = 0; vi < model_.bufferViews.size(); ++vi) {
            tinygltf::BufferView& bv = model_.bufferViews[vi];
            const auto it = bv.extensions.find("EXT_meshopt_compression");
            if (it == bv.extensions.end()) continue;
            const std::string where =
                "bufferViews[" + std::to_string(vi) + "].extensions.EXT_meshopt_compression";
            const tinygltf::Value& e = it->second;
            auto integer = [&](const char* key, double lo, double hi) -> size_t {
                if (!e.Has(key) || !e.Get(key).IsNumber())
                    fail(where, std::string("expected a number \"") + key + "\"");
                const double v = e.Get(key).GetNumberAsDouble();
                if (!(v >= lo && v <= hi) || v != std::floor(v))
                    fail(where + "." + key, "expected an integer in [" + format_number(lo) + ", " +
                                                format_number(hi) + "], found " + format_number(v));
                return size_t(v);
            };
            const size_t src_buffer = integer("buffer", 0, double(model_.buffers.size()) - 1);
            const size_t src_offset = e.Has("byteOffset") ? integer("byteOffset", 0, 1e15) : 0;
            const size_t src_length = integer("byteLength", 0, 1e15);
            const size_t stride = integer("byteStride", 1, 256);
            const size_t count = integer("count", 0, 1e15);
            const std::string mode =
                e.Has("mode") && e.Get("mode").IsString() ? e.Get("mode").Get<std::string>() : "";
            const std::string filter = e.Has("filter") && e.Get("filter").IsString()
                                           ? e.Get("filter").Get<std::string>()
                                           : "NONE";
            const auto& src = model_.buffers[src_buffer].data;
            if (src_offset > src.size() || src_length > src.size() - src_offset)
                fail(where,
                     "its compressed bytes lie outside buffer " + std::to_string(src_buffer));
            const double out_bytes = double(count) * double(stride);
            if (out_bytes > memory_limit())
                fail(where, "decoding " + std::to_string(count) + " x " + std::to_string(stride) +
                                " bytes is more than the memory limit allows (--max-memory)");
            if (bv.buffer < 0 || size_t(bv.buffer) >= model_.buffers.size() ||
                out_bytes > double(bv.byteLength))
                fail("bufferViews[" + std::to_string(vi) + "]",
                     "its buffer or byteLength cannot hold the " + format_number(out_bytes) +
                         " decoded bytes");
            std::vector<unsigned char> out(static_cast<size_t>(out_bytes));
            const unsigned char* in = src.data() + src_offset;
            int rc = -1;
            if (mode == "ATTRIBUTES") {
                if (stride % 4 != 0) fail(where + ".byteStride", "expected a multiple of 4");
                rc = meshopt_decodeVertexBuffer(out.data(), count, stride, in, src_length);
            } else if (mode == "TRIANGLES" || mode == "INDICES") {
                if (stride != 2 && stride != 4) fail(where + ".byteStride", "expected 2 or 4");
                if (mode == "TRIANGLES" && count % 3 != 0)
                    fail(where + ".count", "expected a multiple of 3 for TRIANGLES");
                rc = mode == "TRIANGLES"
                         ? meshopt_decodeIndexBuffer(out.data(), count, stride, in, src_length)
                         : meshopt_decodeIndexSequence(out.data(), count, stride, in, src_length);
            } else {
                fail(where + ".mode",
                     "expected ATTRIBUTES, TRIANGLES or INDICES, found \"" + mode + "\"");
            }
            if (rc != 0)
                fail(where, "the compressed bytes do not decode (meshopt error " +
                                std::to_string(rc) + ")");
            if (filter == "OCTAHEDRAL") {
                if (stride != 4 && stride != 8) fail(where, "OCTAHEDRAL needs byteStride 4 or 8");
                meshopt_decodeFilterOct(out.data(), count, stride);
            } else if (filter == "QUATERNION") {
                if (stride != 8) fail(where, "QUATERNION needs byteStride 8");
                meshopt_decodeFilterQuat(out.data(), count, stride);
            } else if (filter == "EXPONENTIAL") {
                if (stride % 4 != 0) fail(where, "EXPONENTIAL needs a byteStride multiple of 4");
                meshopt_decodeFilterExp(out.data(), count, stride);
            } else if (filter != "NONE") {
                fail(where + ".filter", "unknown filter \"" + filter + "\"");
            }
            auto& dst = model_.buffers[size_t(bv.buffer)].data;
            const size_t need = bv.byteOffset + out.size();
            if (auto f = fallback_lengths_.find(size_t(bv.buffer));
                f != fallback_lengths_.end() && need > f->second)
                fail("bufferViews[" + std::to_string(vi) + "]",
                     "it reaches past its fallback buffer's byteLength " +
                         std::to_string(f->second));
            if (dst.size() < need) dst.resize(need, 0);
            if (!out.empty()) std::memcpy(dst.data() + bv.byteOffset, out.data(), out.size());
            ++meshopt_views_;
        }
    }

    /// A primitive's KHR_draco_mesh_compression object decoded into md.
    void decode_draco(const tinygltf::Value& ext, const std::string& where, MeshData& md) {
        if (!ext.IsObject() || !ext.Has("bufferView") || !ext.Get("bufferView").IsInt())
            fail(where, "expected an object with a bufferView");
        const int view = ext.Get("bufferView").GetNumberAsInt();
        if (view < 0 || size_t(view) >= model_.bufferViews.size())
            fail(where + ".bufferView", "bufferView " + std::to_string(view) +
                                            " does not exist (the file has " +
                                            std::to_string(model_.bufferViews.size()) + ")");
        const tinygltf::BufferView& bv = model_.bufferViews[size_t(view)];
        if (bv.buffer < 0 || size_t(bv.buffer) >= model_.buffers.size() ||
            bv.byteOffset > model_.buffers[size_t(bv.buffer)].data.size() ||
            bv.byteLength > model_.buffers[size_t(bv.buffer)].data.size() - bv.byteOffset)
            fail("bufferViews[" + std::to_string(view) + "]", "its bytes lie outside its buffer");
        std::map<std::string, int> ids;
        if (ext.Has("attributes") && ext.Get("attributes").IsObject()) {
            const tinygltf::Value& at = ext.Get("attributes");
            for (const auto& key : at.Keys())
                if (at.Get(key).IsInt()) ids[key] = at.Get(key).GetNumberAsInt();
        }
        const unsigned char* data = model_.buffers[size_t(bv.buffer)].data.data() + bv.byteOffset;
        const std::string why = decode_draco_mesh(data, bv.byteLength, ids, memory_limit(), md);
        if (!why.empty()) fail(where, why);
        draco_prims_++;
    }

    /// Why a required extension stops the import.
    static std::string unhonoured(const std::string& e) {
        std::string what =
            "the file requires extension \"" + e + "\", which ntraycer cannot honour";
        if (e == "KHR_texture_basisu")
            what +=
                " (its KTX2 textures: no Debian library decodes them; a file whose textures "
                "have PNG or JPEG fallbacks lists the extension as used, not required)";
        return what;
    }

    /// The bytes this import may allocate: the caller's limit, and never more than the input
    /// limit (--max-memory, or 90 % of the machine's memory for commands without it).
    double memory_limit() const { return std::min(opt_.max_file_bytes, input_byte_limit()); }

    /// tinygltf's image decoder, behind a check of the image's header: an image that claims a
    /// huge size (a 750 KB PNG of 16000 x 16000) is not decoded. A refused image loads as no
    /// image (the material renders without it, with the reason in the report's warnings).
    static bool load_image_data(tinygltf::Image* image, const int index, std::string* err,
                                std::string* warn, int req_width, int req_height,
                                const unsigned char* bytes, int size, void* user) {
        auto* self = static_cast<GltfImporter*>(user);
        const std::string why =
            refuse_encoded_image(bytes, size_t(std::max(size, 0)), self->memory_limit());
        if (!why.empty()) {
            self->image_refusals_[index] = why;
            image->width = image->height = 0;
            image->image.clear();
            return true;
        }
        return tinygltf::LoadImageData(image, index, err, warn, req_width, req_height, bytes, size,
                                       nullptr);
    }

    void check_extensions() {
        for (const auto& e : model_.extensionsRequired)
            if (!kHonoured.count(e)) fail("extensionsRequired", unhonoured(e));
        for (const auto& e : model_.extensionsUsed) {
            if (e == "KHR_mesh_quantization") quantized_ = true;
            auto it = kHonoured.find(e);
            out_.report.extensions.push_back(e + ": " +
                                             (it != kHonoured.end() ? it->second
                                              : e == "KHR_texture_basisu"
                                                  ? "KTX2 images not decoded (no Debian library "
                                                    "decodes them); each texture uses its PNG or "
                                                    "JPEG fallback where the file gives one"
                                                  : std::string("ignored")));
        }
    }

    /// What the report says of the file's features beyond materials and extensions.
    void report_features() {
        auto& f = out_.report.features;
        auto count = [](size_t n, const char* one, const char* many) {
            return std::to_string(n) + " " + (n == 1 ? one : many);
        };
        if (!model_.skins.empty())
            f.push_back("skins (" + count(model_.skins.size(), "skin", "skins") +
                        "): rendered in the bind pose (the meshes as stored; joints not applied)");
        if (morphed_meshes_)
            f.push_back("morph targets (" + count(morphed_meshes_, "mesh", "meshes") +
                        "): rendered at the meshes' default weights (mesh.weights; node weights "
                        "and animated weights not applied)");
        // Per mesh: which are skinned or morphed, and so shown in their bind pose or at their
        // default weights (at most 20 named; the rest counted).
        std::set<int> skinned;
        for (const auto& n : model_.nodes)
            if (n.skin >= 0 && n.mesh >= 0) skinned.insert(n.mesh);
        size_t listed = 0, unlisted = 0;
        for (size_t mi = 0; mi < model_.meshes.size(); ++mi) {
            const tinygltf::Mesh& m = model_.meshes[mi];
            bool morphed = false;
            for (const auto& pr : m.primitives) morphed = morphed || !pr.targets.empty();
            const bool skin = skinned.count(int(mi)) != 0;
            if (!skin && !morphed) continue;
            if (listed == 20) {
                ++unlisted;
                continue;
            }
            ++listed;
            f.push_back("meshes[" + std::to_string(mi) + "]" +
                        (m.name.empty() ? "" : " \"" + m.name + "\"") + ": " +
                        (skin ? "skinned, rendered in its bind pose" : "") +
                        (skin && morphed ? "; " : "") +
                        (morphed ? "morph targets at its default weights" : ""));
        }
        if (unlisted)
            f.push_back("and " + count(unlisted, "more skinned or morphed mesh",
                                       "more skinned or morphed meshes"));
        if (!model_.animations.empty())
            f.push_back("animations (" +
                        count(model_.animations.size(), "animation", "animations") +
                        "): not played; every node in the pose the file stores for it");
        if (colored_prims_)
            f.push_back("vertex colours (COLOR_0 on " +
                        count(colored_prims_, "primitive", "primitives") +
                        "): honoured, multiplying the base colour");
        if (uv1_prims_)
            f.push_back("a second set of texture coordinates (TEXCOORD_1 on " +
                        count(uv1_prims_, "primitive", "primitives") +
                        "): honoured where a texture's texCoord selects it");
        if (file_tangents_ || generated_tangents_)
            f.push_back(std::string("tangents for normal maps: ") +
                        (file_tangents_ ? "the file's TANGENT" : "") +
                        (file_tangents_ && generated_tangents_ ? ", and " : "") +
                        (generated_tangents_ ? "generated (MikkTSpace's construction) where "
                                               "TANGENT is absent"
                                             : ""));
        if (used_extensions_.count("KHR_texture_transform"))
            f.push_back("texture transforms (KHR_texture_transform): honoured");
        if (!model_.cameras.empty())
            f.push_back("cameras (" + count(model_.cameras.size(), "camera", "cameras") +
                        "): read; a rendered model file uses the first perspective one");
        size_t sparse = 0;
        for (const auto& a : model_.accessors) sparse += a.sparse.isSparse;
        if (sparse) f.push_back("sparse accessors (" + std::to_string(sparse) + "): honoured");
    }

    // ---- accessors -------------------------------------------------------------------------

    /// The bytes of `count` elements of `elem_size` bytes at `offset` in buffer view `view`
    /// (its stride, or packed), after checking they lie inside it and it inside its buffer.
    const unsigned char* view_data(int view, size_t offset, size_t count, size_t elem_size,
                                   const std::string& where, size_t& stride) {
        if (view < 0 || size_t(view) >= model_.bufferViews.size())
            fail(where + ".bufferView", "buffer view " + std::to_string(view) + " does not exist");
        const tinygltf::BufferView& bv = model_.bufferViews[size_t(view)];
        std::string bp = "bufferViews[" + std::to_string(view) + "]";
        if (bv.buffer < 0 || size_t(bv.buffer) >= model_.buffers.size())
            fail(bp + ".buffer", "buffer " + std::to_string(bv.buffer) + " does not exist");
        const tinygltf::Buffer& buf = model_.buffers[size_t(bv.buffer)];
        if (bv.byteOffset > buf.data.size() || bv.byteLength > buf.data.size() - bv.byteOffset)
            fail(bp, "byteOffset " + std::to_string(bv.byteOffset) + " + byteLength " +
                         std::to_string(bv.byteLength) + " exceeds the buffer's " +
                         std::to_string(buf.data.size()) + " bytes");
        stride = bv.byteStride ? bv.byteStride : elem_size;
        if (stride < elem_size) fail(bp + ".byteStride", "stride is smaller than one element");
        if (count == 0) return nullptr;
        // Overflow-safe: count, offset and stride come from the file.
        const size_t need_last = offset + elem_size;
        if (offset > bv.byteLength || count - 1 > bv.byteLength / stride ||
            need_last > bv.byteLength || (count - 1) * stride > bv.byteLength - need_last)
            fail(where, "count " + std::to_string(count) + " with stride " +
                            std::to_string(stride) + " reads past the end of " + bp + " (" +
                            std::to_string(bv.byteLength) + " bytes)");
        return buf.data.data() + bv.byteOffset + offset;
    }

    /// Bytes and stride of an accessor after checking it lies inside its buffer. A sparse
    /// accessor is made dense once (its base, or zeros without one, with the listed elements
    /// replaced) and read from that copy.
    const unsigned char* accessor_data(int index, const std::string& where, size_t& stride,
                                       size_t& elem_size) {
        if (index < 0 || size_t(index) >= model_.accessors.size())
            fail(where, "accessor " + std::to_string(index) + " does not exist (the file has " +
                            std::to_string(model_.accessors.size()) + ")");
        const tinygltf::Accessor& a = model_.accessors[size_t(index)];
        std::string ap = "accessors[" + std::to_string(index) + "]";
        int comps = tinygltf::GetNumComponentsInType(uint32_t(a.type));
        int csize = tinygltf::GetComponentSizeInBytes(uint32_t(a.componentType));
        if (comps <= 0 || csize <= 0) fail(ap, "invalid type or componentType");
        elem_size = size_t(comps) * size_t(csize);
        if (!a.sparse.isSparse)
            return view_data(a.bufferView, a.byteOffset, a.count, elem_size, ap, stride);
        stride = elem_size;
        if (auto it = dense_.find(index); it != dense_.end()) return it->second.data();
        if (double(a.count) * double(elem_size) > opt_.max_file_bytes)
            fail(ap, "count " + std::to_string(a.count) + " x " + std::to_string(elem_size) +
                         " bytes is more than the memory limit allows (--max-memory)");
        std::vector<unsigned char> dense(a.count * elem_size, 0);
        if (a.bufferView >= 0) {
            size_t base_stride;
            const unsigned char* base =
                view_data(a.bufferView, a.byteOffset, a.count, elem_size, ap, base_stride);
            for (size_t i = 0; i < a.count; ++i)
                std::memcpy(dense.data() + i * elem_size, base + i * base_stride, elem_size);
        }
        const std::string sp = ap + ".sparse";
        if (a.sparse.count < 1 || size_t(a.sparse.count) > a.count)
            fail(sp + ".count", "must be between 1 and the accessor's count " +
                                    std::to_string(a.count) + ", not " +
                                    std::to_string(a.sparse.count));
        const size_t n = size_t(a.sparse.count);
        const int icomp = a.sparse.indices.componentType;
        const size_t isize = icomp == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE    ? 1
                             : icomp == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ? 2
                             : icomp == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT   ? 4
                                                                               : 0;
        if (!isize)
            fail(sp + ".indices.componentType",
                 "must be UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT");
        if (a.sparse.indices.byteOffset < 0 || a.sparse.values.byteOffset < 0)
            fail(sp, "a negative byteOffset");
        size_t istride, vstride;
        const unsigned char* idx =
            view_data(a.sparse.indices.bufferView, size_t(a.sparse.indices.byteOffset), n, isize,
                      sp + ".indices", istride);
        const unsigned char* val =
            view_data(a.sparse.values.bufferView, size_t(a.sparse.values.byteOffset), n, elem_size,
                      sp + ".values", vstride);
        for (size_t k = 0; k < n; ++k) {
            uint32_t i = 0;
            std::memcpy(&i, idx + k * istride, isize);  // little-endian, as glTF stores it
            if (i >= a.count)
                fail(sp + ".indices", "index " + std::to_string(i) + " (entry " +
                                          std::to_string(k) + ") is not below the count " +
                                          std::to_string(a.count));
            std::memcpy(dense.data() + size_t(i) * elem_size, val + k * vstride, elem_size);
        }
        return dense_.emplace(index, std::move(dense)).first->second.data();
    }

    /// Reads the optional vertex attribute `name` of a primitive into dst, which must then hold
    /// `count` elements (POSITION's); false where the primitive has no such attribute.
    template <int N>
    bool read_attribute(const tinygltf::Primitive& pr, const char* name, const std::string& where,
                        bool allow_normalized, size_t count, std::vector<glm::vec<N, float>>& dst) {
        const auto it = pr.attributes.find(name);
        if (it == pr.attributes.end()) return false;
        const std::string at = where + ".attributes." + name;
        auto v = read_floats<N>(it->second, at, allow_normalized);
        if (v.size() != count) fail(at, "count differs from POSITION");
        dst.assign(v.begin(), v.end());
        return true;
    }

    /// One component of an accessor element as a float: FLOAT as it is, a normalized integer
    /// mapped to [0, 1] (unsigned) or [-1, 1] (signed, as glTF's max(c / (2^(n-1) - 1), -1)), an
    /// integer that is not normalized as its value.
    static float component(const unsigned char* e, int k, int type, bool normalized) {
        switch (type) {
            case TINYGLTF_COMPONENT_TYPE_FLOAT: {
                float v;
                std::memcpy(&v, e + 4 * k, 4);
                return v;
            }
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
                return normalized ? float(e[k]) / 255.f : float(e[k]);
            case TINYGLTF_COMPONENT_TYPE_BYTE: {
                const auto c = float(int8_t(e[k]));
                return normalized ? std::max(c / 127.f, -1.f) : c;
            }
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
                uint16_t c;
                std::memcpy(&c, e + 2 * k, 2);
                return normalized ? float(c) / 65535.f : float(c);
            }
            default: {  // SHORT (the caller admits no other type)
                int16_t c;
                std::memcpy(&c, e + 2 * k, 2);
                return normalized ? std::max(float(c) / 32767.f, -1.f) : float(c);
            }
        }
    }

    /// Reads a float vector attribute of N components: FLOAT, or normalized UNSIGNED_BYTE/SHORT
    /// where the core specification allows them (allow_normalized: texture coordinates,
    /// colours, weights); with KHR_mesh_quantization also BYTE and SHORT, normalized or not,
    /// and UNSIGNED_BYTE/SHORT that are not normalized (positions, texture coordinates; normals
    /// and tangents normalized), as the extension allows.
    template <int N>
    std::vector<glm::vec<N, float>> read_floats(int index, const std::string& where,
                                                bool allow_normalized) {
        size_t stride, esize;
        const unsigned char* p = accessor_data(index, where, stride, esize);
        const tinygltf::Accessor& a = model_.accessors[size_t(index)];
        if (tinygltf::GetNumComponentsInType(uint32_t(a.type)) != N)
            fail(where, "expected a VEC" + std::to_string(N) + " accessor");
        const int ct = a.componentType;
        const bool is_int =
            ct == TINYGLTF_COMPONENT_TYPE_BYTE || ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
            ct == TINYGLTF_COMPONENT_TYPE_SHORT || ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
        if (ct != TINYGLTF_COMPONENT_TYPE_FLOAT && !is_int)
            fail(where, "unsupported component type " + std::to_string(ct));
        const bool core_normalized = allow_normalized && a.normalized &&
                                     (ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
                                      ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT);
        if (is_int && !core_normalized && !quantized_)
            fail(where, "component type " + std::to_string(ct) +
                            (a.normalized ? " (normalized)" : "") +
                            " for this attribute needs KHR_mesh_quantization, which the file "
                            "does not use");
        std::vector<glm::vec<N, float>> out(a.count);
        for (size_t i = 0; i < a.count; ++i) {
            const unsigned char* e = p + i * stride;
            for (int k = 0; k < N; ++k) {
                const float v = component(e, k, a.componentType, a.normalized);
                if (!std::isfinite(v))
                    fail(where,
                         "element " + std::to_string(i) + " is not a finite number (NaN or Inf)");
                out[i][k] = v;
            }
        }
        return out;
    }

    std::vector<uint32_t> read_indices(int index, const std::string& where) {
        size_t stride, esize;
        const unsigned char* p = accessor_data(index, where, stride, esize);
        const tinygltf::Accessor& a = model_.accessors[size_t(index)];
        if (a.type != TINYGLTF_TYPE_SCALAR) fail(where, "index accessor must be SCALAR");
        std::vector<uint32_t> out(a.count);
        for (size_t i = 0; i < a.count; ++i) {
            const unsigned char* e = p + i * stride;
            switch (a.componentType) {
                case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
                    out[i] = e[0];
                    break;
                case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
                    uint16_t s;
                    std::memcpy(&s, e, 2);
                    out[i] = s;
                    break;
                }
                case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
                    std::memcpy(&out[i], e, 4);
                    break;
                default:
                    fail(where,
                         "index componentType must be UNSIGNED_BYTE, UNSIGNED_SHORT or "
                         "UNSIGNED_INT");
            }
        }
        return out;
    }

    /// COLOR_0: VEC3 or VEC4, FLOAT or normalized UNSIGNED_BYTE / UNSIGNED_SHORT, as RGBA.
    std::vector<Vec4> read_colors(int index, const std::string& where) {
        if (index < 0 || size_t(index) >= model_.accessors.size())
            fail(where, "accessor " + std::to_string(index) + " does not exist");
        const int comps =
            tinygltf::GetNumComponentsInType(uint32_t(model_.accessors[size_t(index)].type));
        std::vector<Vec4> out;
        if (comps == 3) {
            for (const Vec3& c : read_floats<3>(index, where, true)) out.push_back(Vec4(c, 1.f));
        } else if (comps == 4) {
            for (const Vec4& c : read_floats<4>(index, where, true)) out.push_back(c);
        } else {
            fail(where, "expected a VEC3 or VEC4 accessor");
        }
        for (Vec4& c : out) c = glm::clamp(c, Vec4(0.f), Vec4(1.f));
        return out;
    }

    // ---- meshes ----------------------------------------------------------------------------

    struct Prim {
        std::shared_ptr<const MeshData> data;
        uint32_t material;
    };

    /// Adds the morph targets' POSITION and NORMAL displacements at the mesh's default weights
    /// (the shape the mesh has when nothing animates it).
    void apply_morph_weights(const tinygltf::Mesh& mesh, const tinygltf::Primitive& pr,
                             const std::string& where, MeshData& md) {
        if (pr.targets.empty()) return;
        if (mesh_counted_for_morph_ != &mesh) {
            mesh_counted_for_morph_ = &mesh;
            ++morphed_meshes_;
        }
        for (size_t k = 0; k < pr.targets.size() && k < mesh.weights.size(); ++k) {
            const double w = mesh.weights[k];
            if (w == 0.0 || !std::isfinite(w)) continue;
            const std::string tw = where + ".targets[" + std::to_string(k) + "]";
            for (const char* attr : {"POSITION", "NORMAL"}) {
                auto it = pr.targets[k].find(attr);
                if (it == pr.targets[k].end()) continue;
                std::vector<Vec3>& dst = attr[0] == 'P' ? md.positions : md.normals;
                if (dst.empty()) continue;
                auto d = read_floats<3>(it->second, tw + "." + attr, true);
                if (d.size() != dst.size()) fail(tw + "." + attr, "count differs from POSITION");
                for (size_t i = 0; i < d.size(); ++i) dst[i] += float(w) * d[i];
            }
        }
        for (const Vec3& v : md.positions)
            if (!is_finite(v)) fail(where + ".targets", "the morphed positions are not finite");
    }

    std::vector<Prim>& mesh_prims(int mesh_index, const std::string& node_where) {
        auto it = meshes_.find(mesh_index);
        if (it != meshes_.end()) return it->second;
        if (mesh_index < 0 || size_t(mesh_index) >= model_.meshes.size())
            fail(node_where + ".mesh", "mesh " + std::to_string(mesh_index) + " does not exist");
        std::vector<Prim> prims;
        const tinygltf::Mesh& mesh = model_.meshes[size_t(mesh_index)];
        out_.report.meshes++;
        for (size_t pi = 0; pi < mesh.primitives.size(); ++pi) {
            const tinygltf::Primitive& pr = mesh.primitives[pi];
            std::string where =
                "meshes[" + std::to_string(mesh_index) + "].primitives[" + std::to_string(pi) + "]";
            if (pr.mode != TINYGLTF_MODE_TRIANGLES && pr.mode != TINYGLTF_MODE_TRIANGLE_STRIP &&
                pr.mode != TINYGLTF_MODE_TRIANGLE_FAN) {
                warn(where + ": mode " + std::to_string(pr.mode) + " (points or lines) skipped");
                continue;
            }
            auto pos_it = pr.attributes.find("POSITION");
            if (pos_it == pr.attributes.end()) fail(where + ".attributes", "missing POSITION");
            auto md = std::make_shared<MeshData>();
            // A Draco primitive is decoded from its extension's bufferView; its accessors hold
            // only counts and bounds.
            const auto draco = pr.extensions.find("KHR_draco_mesh_compression");
            if (draco != pr.extensions.end()) {
                decode_draco(draco->second, where + ".extensions.KHR_draco_mesh_compression", *md);
                if (pr.mode != TINYGLTF_MODE_TRIANGLES)
                    fail(where, "a Draco primitive must be a triangle list (mode 4)");
                if (!md->tangents.empty()) file_tangents_ = true;
                if (!md->colors.empty()) ++colored_prims_;
                uv1_prims_ += !md->uvs1.empty();
            } else {
                auto pos = read_floats<3>(pos_it->second, where + ".attributes.POSITION", false);
                md->positions.assign(pos.begin(), pos.end());
                read_attribute(pr, "NORMAL", where, false, pos.size(), md->normals);
                read_attribute(pr, "TEXCOORD_0", where, true, pos.size(), md->uvs);
                read_attribute(pr, "TEXCOORD_1", where, true, pos.size(), md->uvs1);
                if (read_attribute(pr, "TANGENT", where, false, pos.size(), md->tangents))
                    file_tangents_ = true;
                if (auto c = pr.attributes.find("COLOR_0"); c != pr.attributes.end()) {
                    md->colors = read_colors(c->second, where + ".attributes.COLOR_0");
                    if (md->colors.size() != pos.size())
                        fail(where + ".attributes.COLOR_0", "count differs from POSITION");
                    ++colored_prims_;
                }
                uv1_prims_ += !md->uvs1.empty();
                apply_morph_weights(mesh, pr, where, *md);
                std::vector<uint32_t> idx;
                if (pr.indices >= 0) {
                    idx = read_indices(pr.indices, where + ".indices");
                    for (size_t i = 0; i < idx.size(); ++i)
                        if (idx[i] >= pos.size())
                            fail(where + ".indices", "index " + std::to_string(idx[i]) +
                                                         " at position " + std::to_string(i) +
                                                         " is out of range (" +
                                                         std::to_string(pos.size()) + " vertices)");
                } else {
                    idx.resize(pos.size());
                    for (size_t i = 0; i < idx.size(); ++i) idx[i] = uint32_t(i);
                }
                // Triangle lists from strips and fans (strips alternate winding to keep it
                // consistent).
                if (pr.mode == TINYGLTF_MODE_TRIANGLES) {
                    if (idx.size() % 3 != 0)
                        warn(where + ": " + std::to_string(idx.size() % 3) +
                             " trailing indices ignored");
                    idx.resize(idx.size() - idx.size() % 3);
                    md->indices = std::move(idx);
                } else if (pr.mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
                    for (size_t i = 2; i < idx.size(); ++i) {
                        if (i % 2 == 0)
                            md->indices.insert(md->indices.end(), {idx[i - 2], idx[i - 1], idx[i]});
                        else
                            md->indices.insert(md->indices.end(), {idx[i - 1], idx[i - 2], idx[i]});
                    }
                } else {
                    for (size_t i = 2; i < idx.size(); ++i)
                        md->indices.insert(md->indices.end(), {idx[0], idx[i - 1], idx[i]});
                }
            }
            out_.report.primitives++;
            out_.report.triangles += md->indices.size() / 3;
            if (md->indices.empty()) continue;
            const uint32_t mat = material(pr.material, where + ".material");
            // A normal map needs tangents: the file's, or MikkTSpace's from the normal map's
            // texture coordinates.
            if (const auto nm = normal_map_uv_.find(mat);
                nm != normal_map_uv_.end() && md->tangents.empty()) {
                const bool has_uv = nm->second == 0 ? !md->uvs.empty() : !md->uvs1.empty();
                if (md->normals.empty() || !has_uv) {
                    warn(where +
                         ": the material's normal map is ignored here: the primitive has no " +
                         (md->normals.empty() ? std::string("NORMAL")
                                              : "TEXCOORD_" + std::to_string(nm->second)));
                } else {
                    generate_tangents(*md, nm->second);
                    generated_tangents_ = true;
                }
            }
            prims.push_back({std::move(md), mat});
        }
        return meshes_[mesh_index] = std::move(prims);
    }

    // ---- materials and textures ------------------------------------------------------------

    static double ext_number(const tinygltf::ExtensionMap& ext, const char* name, const char* key,
                             double def) {
        auto it = ext.find(name);
        if (it == ext.end() || !it->second.IsObject()) return def;
        const tinygltf::Value& v = it->second.Get(key);
        return v.IsNumber() ? v.GetNumberAsDouble() : def;
    }
    /// An extension's object, or nullptr.
    static const tinygltf::Value* ext_object(const tinygltf::ExtensionMap& ext, const char* name) {
        auto it = ext.find(name);
        return it != ext.end() && it->second.IsObject() ? &it->second : nullptr;
    }
    /// A number of an object value, def where absent.
    static double value_number(const tinygltf::Value* v, const char* key, double def) {
        if (!v || !v->Has(key)) return def;
        const tinygltf::Value& x = v->Get(key);
        return x.IsNumber() ? x.GetNumberAsDouble() : def;
    }
    /// Three numbers of an object value (a colour), def where absent.
    static Color value_color(const tinygltf::Value* v, const char* key, Color def) {
        if (!v || !v->Has(key)) return def;
        const tinygltf::Value& a = v->Get(key);
        if (!a.IsArray() || a.ArrayLen() < 3) return def;
        Color c;
        for (int k = 0; k < 3; ++k) {
            if (!a.Get(k).IsNumber()) return def;
            c[k] = float(a.Get(k).GetNumberAsDouble());
        }
        return c;
    }

    /// A texture reference as glTF writes it: textureInfo and its KHR_texture_transform.
    struct TexRef {
        int index = -1, texcoord = 0;
        const tinygltf::Value* transform = nullptr;  ///< KHR_texture_transform object
        double scale = 1;                            ///< normalTextureInfo.scale
    };
    static TexRef ref(const tinygltf::TextureInfo& t) {
        return {t.index, t.texCoord, ext_object(t.extensions, "KHR_texture_transform"), 1};
    }
    static TexRef ref(const tinygltf::NormalTextureInfo& t) {
        return {t.index, t.texCoord, ext_object(t.extensions, "KHR_texture_transform"), t.scale};
    }
    /// A textureInfo inside an extension object (e.g. KHR_materials_transmission's
    /// transmissionTexture), or none.
    static TexRef ref(const tinygltf::Value* ext, const char* key) {
        TexRef r;
        if (!ext || !ext->Has(key) || !ext->Get(key).IsObject()) return r;
        const tinygltf::Value& t = ext->Get(key);
        if (t.Has("index") && t.Get("index").IsInt()) r.index = t.Get("index").GetNumberAsInt();
        if (t.Has("texCoord") && t.Get("texCoord").IsInt())
            r.texcoord = t.Get("texCoord").GetNumberAsInt();
        if (t.Has("scale") && t.Get("scale").IsNumber())
            r.scale = t.Get("scale").GetNumberAsDouble();
        if (t.Has("extensions") && t.Get("extensions").IsObject()) {
            const tinygltf::Value& e = t.Get("extensions");
            if (e.Has("KHR_texture_transform") && e.Get("KHR_texture_transform").IsObject())
                r.transform = &e.Get("KHR_texture_transform");
        }
        return r;
    }

    /// An image's texels as a texture, or nothing (warned) where its file is missing or cannot
    /// be decoded: the material then renders without that texture, as Blender's importer
    /// imports it. A URI whose %-decoded file does not exist is tried as written, for files
    /// saved with the escapes in their names (as some exporters do).
    std::optional<Texture> decode_image(const tinygltf::Image& img, const std::string& ip,
                                        bool srgb, const std::string& where) {
        const bool external = !img.uri.empty() && img.uri.rfind("data:", 0) != 0;
        const std::string name = external ? img.uri : ip;
        const size_t texels = size_t(std::max(img.width, 0)) * size_t(std::max(img.height, 0));
        const int bytes = img.bits == 16 ? 2 : 1;
        if (!img.image.empty() && img.width > 0 && img.height > 0 &&
            (img.bits == 8 || img.bits == 16) && img.component >= 1 && img.component <= 4 &&
            img.image.size() >= texels * size_t(img.component * bytes)) {
            std::vector<unsigned char> px8;
            const unsigned char* px = img.image.data();
            if (bytes == 2) {  // 16-bit: keep the high byte of each native-endian sample
                px8.resize(texels * size_t(img.component));
                for (size_t i = 0; i < px8.size(); ++i) {
                    uint16_t v;
                    std::memcpy(&v, img.image.data() + 2 * i, 2);
                    px8[i] = (unsigned char)(v >> 8);
                }
                px = px8.data();
            }
            return texture_from_8bit(px, img.width, img.height, img.component, srgb, name);
        }
        if (external && img.uri.find('%') != std::string::npos) {
            namespace fs = std::filesystem;
            const fs::path literal = fs::path(path_).parent_path() / img.uri;
            std::error_code ec;
            if (fs::is_regular_file(literal, ec)) {
                try {
                    Texture t = load_texture_file(literal.string(), srgb);
                    out_.report.files.push_back(literal.string());
                    warn(where + ": " + ip + " \"" + img.uri +
                         "\" was found under its name as written (its %-escapes not decoded, "
                         "which the glTF specification requires)");
                    return t;
                } catch (const std::runtime_error&) {
                    // falls through to the warning below
                }
            }
        }
        warn(where + ": " + ip + (external ? " \"" + img.uri + "\"" : std::string()) +
             " could not be read or decoded (missing file or unsupported image); the material "
             "renders without this texture");
        return std::nullopt;
    }

    /// Decodes texture tex_index (once per colour space) into out_.textures; -1 where the
    /// texture has no usable image (warned).
    int32_t texture(int tex_index, bool srgb, const std::string& where) {
        if (tex_index < 0) return -1;
        if (size_t(tex_index) >= model_.textures.size())
            fail(where, "texture " + std::to_string(tex_index) + " does not exist");
        auto key = std::make_pair(tex_index, srgb);
        if (auto it = textures_.find(key); it != textures_.end()) return it->second;
        const tinygltf::Texture& t = model_.textures[size_t(tex_index)];
        int32_t result = -1;
        if (t.source < 0 || size_t(t.source) >= model_.images.size()) {
            warn(where + ": texture " + std::to_string(tex_index) +
                 (t.extensions.count("KHR_texture_basisu")
                      ? " has only a KTX2 image (KHR_texture_basisu), which ntraycer cannot "
                        "decode, and no PNG or JPEG fallback; ignored"
                      : " has no usable image; ignored"));
        } else {
            const tinygltf::Image& img = model_.images[size_t(t.source)];
            std::string ip = "images[" + std::to_string(t.source) + "]";
            if (auto r = image_refusals_.find(t.source); r != image_refusals_.end()) {
                warn(where + ": " + ip + ": " + r->second +
                     "; the material renders without this texture");
                textures_[key] = -1;
                return -1;
            }
            std::optional<Texture> decoded = decode_image(img, ip, srgb, where);
            if (!decoded) {
                textures_[key] = -1;
                return -1;
            }
            Texture& tex = *decoded;
            if (t.sampler >= 0 && size_t(t.sampler) < model_.samplers.size()) {
                const tinygltf::Sampler& sm = model_.samplers[size_t(t.sampler)];
                auto wrap = [](int w) {
                    return w == TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE     ? Wrap::Clamp
                           : w == TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT ? Wrap::Mirror
                                                                        : Wrap::Repeat;
                };
                tex.wrap_s = wrap(sm.wrapS);
                tex.wrap_t = wrap(sm.wrapT);
                tex.nearest = sm.magFilter == TINYGLTF_TEXTURE_FILTER_NEAREST;
                // NEAREST and LINEAR minification name no mipmaps; unset or *_MIPMAP_* use them.
                tex.mipmaps = sm.minFilter != TINYGLTF_TEXTURE_FILTER_NEAREST &&
                              sm.minFilter != TINYGLTF_TEXTURE_FILTER_LINEAR;
            }
            result = int32_t(out_.textures.size());
            out_.textures.push_back(std::make_shared<const Texture>(std::move(tex)));
        }
        textures_[key] = result;
        return result;
    }

    /// A texture binding from a reference (the texture decoded, its transform made a matrix);
    /// unbound where the reference names no texture. `used` collects what the report says.
    TextureBinding bind(const TexRef& r, bool srgb, const std::string& where,
                        std::set<std::string>& used) {
        TextureBinding b;
        if (r.index < 0) return b;
        b.texture = texture(r.index, srgb, where);
        if (b.texture < 0) return b;
        b.texcoord = uint8_t(r.texcoord == 1 ? 1 : 0);
        if (r.texcoord > 1)
            warn(where + ": TEXCOORD_" + std::to_string(r.texcoord) +
                 " is not read; TEXCOORD_0 used");
        b.scale = float(r.scale);
        if (r.transform) {
            // uv' = T R S uv (KHR_texture_transform): offset, rotation (radians), scale.
            const tinygltf::Value& x = *r.transform;
            double off[2] = {0, 0}, sc[2] = {1, 1};
            for (int k = 0; k < 2; ++k) {
                if (x.Has("offset") && x.Get("offset").IsArray() && x.Get("offset").ArrayLen() == 2)
                    off[k] = x.Get("offset").Get(k).GetNumberAsDouble();
                if (x.Has("scale") && x.Get("scale").IsArray() && x.Get("scale").ArrayLen() == 2)
                    sc[k] = x.Get("scale").Get(k).GetNumberAsDouble();
            }
            const double rot = value_number(&x, "rotation", 0.0);
            const double c = std::cos(rot), s = std::sin(rot);
            const double m[6] = {c * sc[0], s * sc[1], off[0], -s * sc[0], c * sc[1], off[1]};
            bool finite = true;
            for (int k = 0; k < 6; ++k) {
                b.m[k] = float(m[k]);
                finite = finite && std::isfinite(b.m[k]);
            }
            if (!finite)
                fail(where + ".extensions.KHR_texture_transform", "the transform is not finite");
            b.transformed = true;
            if (x.Has("texCoord") && x.Get("texCoord").IsInt())
                b.texcoord = uint8_t(x.Get("texCoord").GetNumberAsInt() == 1);
            used.insert("KHR_texture_transform");
        }
        return b;
    }

    /// Maps glTF material `index` (-1: the default material) onto a ntraycer material: Pbr in
    /// general, or one of the four simple materials where the glTF material is exactly one (an
    /// untextured smooth mirror, or smooth clear glass with a volume); reports what became of it.
    uint32_t material(int index, const std::string& where) {
        if (auto it = materials_.find(index); it != materials_.end()) return it->second;
        if (index >= 0 && size_t(index) >= model_.materials.size())
            fail(where, "material " + std::to_string(index) + " does not exist");
        tinygltf::Material def;  // the glTF default material
        const tinygltf::Material& m = index >= 0 ? model_.materials[size_t(index)] : def;
        std::string mp =
            index >= 0 ? "materials[" + std::to_string(index) + "]" : "default material";
        std::string name = index >= 0 ? (m.name.empty() ? mp : m.name) : "(default)";
        const auto& pbr = m.pbrMetallicRoughness;
        std::vector<std::string> notes;
        std::set<std::string> used;
        Pbr p;
        PbrTextures tx;
        auto unit = [](double v) {
            return float(std::isfinite(v) ? std::clamp(v, 0.0, 1.0) : 0.0);
        };
        if (pbr.baseColorFactor.size() >= 4) {
            for (int k = 0; k < 3; ++k) p.base_color[k] = unit(pbr.baseColorFactor[size_t(k)]);
            p.alpha = unit(pbr.baseColorFactor[3]);
        }
        p.metallic = unit(pbr.metallicFactor);
        p.roughness = unit(pbr.roughnessFactor);
        tx.base_color = bind(ref(pbr.baseColorTexture), true,
                             mp + ".pbrMetallicRoughness.baseColorTexture", used);
        tx.metallic_roughness = bind(ref(pbr.metallicRoughnessTexture), false,
                                     mp + ".pbrMetallicRoughness.metallicRoughnessTexture", used);
        tx.normal = bind(ref(m.normalTexture), false, mp + ".normalTexture", used);
        tx.emissive = bind(ref(m.emissiveTexture), true, mp + ".emissiveTexture", used);
        if (m.occlusionTexture.index >= 0)
            notes.push_back(
                "occlusionTexture read but not needed: a path tracer computes the occlusion "
                "itself");
        // Emission: emissiveFactor x KHR_materials_emissive_strength (x emissiveTexture at a hit).
        const double strength =
            ext_number(m.extensions, "KHR_materials_emissive_strength", "emissiveStrength", 1.0);
        if (m.emissiveFactor.size() >= 3)
            for (int k = 0; k < 3; ++k)
                p.emissive[k] = float(m.emissiveFactor[size_t(k)] * strength);
        if (!is_finite(p.emissive) || p.emissive.x < 0 || p.emissive.y < 0 || p.emissive.z < 0) {
            warn(mp + ": emissive factor is negative or not finite; ignored");
            p.emissive = Color(0.f);
        }
        if (m.extensions.count("KHR_materials_emissive_strength"))
            used.insert("KHR_materials_emissive_strength");
        p.two_sided = m.doubleSided;
        p.cull_back = !m.doubleSided;
        // Alpha.
        if (m.alphaMode == "MASK") {
            p.alpha_mode = AlphaMode::Mask;
            p.alpha_cutoff = unit(m.alphaCutoff);
        } else if (m.alphaMode == "BLEND") {
            p.alpha_mode = AlphaMode::Blend;
        }
        // KHR_materials_ior, _specular, _transmission, _volume, _clearcoat, _unlit.
        if (const tinygltf::Value* e = ext_object(m.extensions, "KHR_materials_ior")) {
            const double ior = value_number(e, "ior", 1.5);
            p.ior = float(ior >= 1.0 && std::isfinite(ior) ? std::min(ior, 10.0) : 1.5);
            if (!(ior >= 1.0))
                warn(mp + ": KHR_materials_ior " + format_number(ior) + " is below 1; 1.5 used");
            used.insert("KHR_materials_ior");
        }
        if (const tinygltf::Value* e = ext_object(m.extensions, "KHR_materials_specular")) {
            p.specular = unit(value_number(e, "specularFactor", 1.0));
            p.specular_color =
                glm::max(value_color(e, "specularColorFactor", Color(1.f)), Color(0.f));
            tx.specular = bind(ref(e, "specularTexture"), false,
                               mp + ".extensions.KHR_materials_specular.specularTexture", used);
            tx.specular_color =
                bind(ref(e, "specularColorTexture"), true,
                     mp + ".extensions.KHR_materials_specular.specularColorTexture", used);
            used.insert("KHR_materials_specular");
        }
        // Transmission refracts, with or without KHR_materials_volume: glTF calls a material
        // without a volume thin-walled, but Blender's importer gives it to the Principled BSDF's
        // Transmission, which Cycles renders as a refracting surface, and Blender is the
        // reference. The volume's thickness only brings its attenuation, as in the importer.
        p.thin_walled = false;
        if (const tinygltf::Value* e = ext_object(m.extensions, "KHR_materials_transmission")) {
            p.transmission = unit(value_number(e, "transmissionFactor", 0.0));
            tx.transmission =
                bind(ref(e, "transmissionTexture"), false,
                     mp + ".extensions.KHR_materials_transmission.transmissionTexture", used);
            used.insert("KHR_materials_transmission");
        }
        if (const tinygltf::Value* e = ext_object(m.extensions, "KHR_materials_volume")) {
            const double thickness = value_number(e, "thicknessFactor", 0.0);
            p.attenuation_color =
                glm::clamp(value_color(e, "attenuationColor", Color(1.f)), Color(0.f), Color(1.f));
            const double dist = value_number(e, "attenuationDistance", 0.0);
            if (thickness > 0.0 && dist > 0.0 && std::isfinite(dist))
                p.attenuation_distance = float(dist);
            if (ref(e, "thicknessTexture").index >= 0)
                notes.push_back(
                    "thicknessTexture ignored (the ray tracer measures the volume's thickness)");
            used.insert("KHR_materials_volume");
        }
        if (const tinygltf::Value* e = ext_object(m.extensions, "KHR_materials_clearcoat")) {
            p.clearcoat = unit(value_number(e, "clearcoatFactor", 0.0));
            p.clearcoat_roughness = unit(value_number(e, "clearcoatRoughnessFactor", 0.0));
            tx.clearcoat = bind(ref(e, "clearcoatTexture"), false,
                                mp + ".extensions.KHR_materials_clearcoat.clearcoatTexture", used);
            tx.clearcoat_roughness =
                bind(ref(e, "clearcoatRoughnessTexture"), false,
                     mp + ".extensions.KHR_materials_clearcoat.clearcoatRoughnessTexture", used);
            if (ref(e, "clearcoatNormalTexture").index >= 0)
                notes.push_back("clearcoatNormalTexture approximated by the base normal");
            used.insert("KHR_materials_clearcoat");
        }
        if (ext_object(m.extensions, "KHR_materials_unlit")) {
            p.unlit = true;
            used.insert("KHR_materials_unlit");
        }
        if (const tinygltf::Value* e =
                ext_object(m.extensions, "KHR_materials_pbrSpecularGlossiness"))
            spec_gloss(*e, mp, p, tx, notes, used);
        for (const auto& [ext, _] : m.extensions)
            if (!used.count(ext) && !kHonoured.count(ext)) notes.push_back(ext + " ignored");
        for (const auto& u : used) used_extensions_.insert(u);

        // The simple materials, where the glTF material is exactly one of them.
        MappedMaterial mapped = simplest_material(p, tx, out_.pbr_textures);
        const Material& out = mapped.material;
        std::string& desc = mapped.description;
        for (const auto& n : notes) desc += ", " + n;
        out_.report.materials.push_back(name + " -> " + desc);
        uint32_t id = uint32_t(out_.materials.size());
        out_.materials.push_back({name, mp, out});
        materials_[index] = id;
        if (tx.normal.bound() && std::holds_alternative<Pbr>(out))
            normal_map_uv_[id] = tx.normal.texcoord;
        return id;
    }

    /// KHR_materials_pbrSpecularGlossiness, converted to metal-rough: roughness = 1 -
    /// glossiness, and per texel the metallic and base colour that give the same diffuse and
    /// specular reflectance at normal incidence (the Khronos conversion, which Blender's
    /// importer's Diffuse + Glossy shaders approximate as well).
    void spec_gloss(const tinygltf::Value& e, const std::string& mp, Pbr& p, PbrTextures& tx,
                    std::vector<std::string>& notes, std::set<std::string>& used) {
        used.insert("KHR_materials_pbrSpecularGlossiness");
        Color diffuse(1.f), specular = value_color(&e, "specularFactor", Color(1.f));
        float diffuse_alpha = 1.f;
        if (e.Has("diffuseFactor") && e.Get("diffuseFactor").IsArray() &&
            e.Get("diffuseFactor").ArrayLen() == 4) {
            for (int k = 0; k < 3; ++k)
                diffuse[k] = float(e.Get("diffuseFactor").Get(k).GetNumberAsDouble());
            diffuse_alpha = float(e.Get("diffuseFactor").Get(3).GetNumberAsDouble());
        }
        diffuse = glm::clamp(diffuse, Color(0.f), Color(1.f));
        specular = glm::clamp(specular, Color(0.f), Color(1.f));
        const float gloss = float(std::clamp(value_number(&e, "glossinessFactor", 1.0), 0.0, 1.0));
        const TexRef dref = ref(&e, "diffuseTexture"), sref = ref(&e, "specularGlossinessTexture");
        std::set<std::string> u;
        const TextureBinding dt = bind(
            dref, true, mp + ".extensions.KHR_materials_pbrSpecularGlossiness.diffuseTexture", u);
        const TextureBinding st = bind(
            sref, true,
            mp + ".extensions.KHR_materials_pbrSpecularGlossiness.specularGlossinessTexture", u);
        for (const auto& x : u) used.insert(x);
        p.alpha = std::clamp(diffuse_alpha, 0.f, 1.f);
        p.roughness = 1.f - gloss;
        const SpecGloss factors = convert_spec_gloss(diffuse, specular);
        p.base_color = factors.base;
        p.metallic = factors.metallic;
        p.specular = 1.f;
        if (!dt.bound() && !st.bound()) return;
        // Textures: base colour and metallic-roughness computed texel by texel at the diffuse
        // texture's size (or the specular-glossiness one's), the factors folded in.
        const Texture* d = dt.bound() ? out_.textures[size_t(dt.texture)].get() : nullptr;
        const Texture* s = st.bound() ? out_.textures[size_t(st.texture)].get() : nullptr;
        const Texture& size_of = d ? *d : *s;
        const int w = size_of.width, h = size_of.height;
        std::vector<unsigned char> base_px(size_t(w) * h * 4), mr_px(size_t(w) * h * 4);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const Vec2 uv((x + 0.5f) / w, (y + 0.5f) / h);
                const Vec4 dv = d ? d->lookup(uv) : Vec4(1.f), sv = s ? s->lookup(uv) : Vec4(1.f);
                const SpecGloss c = convert_spec_gloss(diffuse * Color(dv), specular * Color(sv));
                const size_t i = 4 * (size_t(y) * w + size_t(x));
                auto srgb_byte = [](float v) {
                    v = std::clamp(v, 0.f, 1.f);
                    const float e8 =
                        v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.f / 2.4f) - 0.055f;
                    return (unsigned char)std::lround(e8 * 255.f);
                };
                for (int k = 0; k < 3; ++k) base_px[i + size_t(k)] = srgb_byte(c.base[k]);
                base_px[i + 3] = (unsigned char)std::lround(std::clamp(dv.w, 0.f, 1.f) * 255.f);
                mr_px[i] = 0;
                mr_px[i + 1] =
                    (unsigned char)std::lround(std::clamp(1.f - gloss * sv.w, 0.f, 1.f) * 255.f);
                mr_px[i + 2] = (unsigned char)std::lround(std::clamp(c.metallic, 0.f, 1.f) * 255.f);
                mr_px[i + 3] = 255;
            }
        Texture base_tex = texture_from_8bit(base_px.data(), w, h, 4, true,
                                             size_of.name + " (converted base colour)");
        Texture mr_tex = texture_from_8bit(mr_px.data(), w, h, 4, false,
                                           size_of.name + " (converted metallic-roughness)");
        base_tex.wrap_s = mr_tex.wrap_s = size_of.wrap_s;
        base_tex.wrap_t = mr_tex.wrap_t = size_of.wrap_t;
        TextureBinding b = d ? dt : st;
        b.texture = int32_t(out_.textures.size());
        out_.textures.push_back(std::make_shared<const Texture>(std::move(base_tex)));
        tx.base_color = b;
        b.texture = int32_t(out_.textures.size());
        out_.textures.push_back(std::make_shared<const Texture>(std::move(mr_tex)));
        tx.metallic_roughness = b;
        // The factors are in the textures now.
        p.base_color = Color(1.f);
        p.roughness = 1.f;
        p.metallic = 1.f;
        notes.push_back("specular-glossiness converted to metallic-roughness texel by texel");
    }

    struct SpecGloss {
        Color base;
        float metallic;
    };
    /// The metal-rough parameters of a specular-glossiness diffuse and specular colour: the
    /// metallic that solves the dielectric (F0 0.04) and metal mix for the two colours'
    /// brightness, then the base colour that keeps both (Khronos' conversion).
    static SpecGloss convert_spec_gloss(const Color& diffuse, const Color& specular) {
        constexpr float kDielectric = 0.04f, kEps = 1e-6f;
        auto brightness = [](const Color& c) {
            return std::sqrt(0.299f * c.x * c.x + 0.587f * c.y * c.y + 0.114f * c.z * c.z);
        };
        const float db = brightness(diffuse), sb = brightness(specular);
        const float one_minus_spec = 1.f - std::max(specular.x, std::max(specular.y, specular.z));
        float metallic = 0.f;
        if (sb >= kDielectric) {
            const float a = kDielectric,
                        b = db * one_minus_spec / (1.f - kDielectric) + sb - 2.f * kDielectric,
                        c = kDielectric - sb;
            const float disc = std::max(0.f, b * b - 4.f * a * c);
            metallic = std::clamp((-b + std::sqrt(disc)) / (2.f * a), 0.f, 1.f);
        }
        const Color from_diffuse =
            diffuse * (one_minus_spec / (1.f - kDielectric) / std::max(1.f - metallic, kEps));
        const Color from_specular =
            (specular - Color(kDielectric * (1.f - metallic))) / std::max(metallic, kEps);
        const Color base = glm::clamp(glm::mix(from_diffuse, from_specular, metallic * metallic),
                                      Color(0.f), Color(1.f));
        return {base, metallic};
    }

    // ---- scene graph -----------------------------------------------------------------------

    Mat4 local_transform(const tinygltf::Node& n, const std::string& where) {
        if (n.matrix.size() == 16) {
            Mat4 m;
            for (int c = 0; c < 4; ++c)
                for (int r = 0; r < 4; ++r)
                    m[c][r] = float(n.matrix[size_t(c * 4 + r)]);  // column-major
            for (int c = 0; c < 4; ++c)
                for (int r = 0; r < 4; ++r)
                    if (!std::isfinite(m[c][r])) fail(where + ".matrix", "not a finite number");
            return m;
        }
        Mat4 t(1.f), r(1.f), s(1.f);
        if (n.translation.size() == 3)
            t = glm::translate(Mat4(1.f), Vec3(float(n.translation[0]), float(n.translation[1]),
                                               float(n.translation[2])));
        if (n.rotation.size() == 4) {
            glm::quat q(float(n.rotation[3]), float(n.rotation[0]), float(n.rotation[1]),
                        float(n.rotation[2]));  // w, x, y, z
            float len = glm::length(q);
            if (!(len > 0.f) || !std::isfinite(len))
                fail(where + ".rotation", "not a valid quaternion");
            r = glm::mat4_cast(q / len);
        }
        if (n.scale.size() == 3)
            s = glm::scale(Mat4(1.f),
                           Vec3(float(n.scale[0]), float(n.scale[1]), float(n.scale[2])));
        Mat4 m = t * r * s;
        for (int c = 0; c < 4; ++c)
            for (int k = 0; k < 4; ++k)
                if (!std::isfinite(m[c][k])) fail(where, "transform is not finite");
        return m;
    }

    void add_light(const tinygltf::Node& n, const Mat4& world, const std::string& where) {
        auto it = n.extensions.find("KHR_lights_punctual");
        if (it == n.extensions.end() || !it->second.IsObject()) return;
        const tinygltf::Value& li = it->second.Get("light");
        if (!li.IsInt())
            fail(where + ".extensions.KHR_lights_punctual.light", "expected a light index");
        int idx = li.GetNumberAsInt();
        if (idx < 0 || size_t(idx) >= model_.lights.size())
            fail(where + ".extensions.KHR_lights_punctual.light",
                 "light " + std::to_string(idx) + " does not exist");
        const tinygltf::Light& l = model_.lights[size_t(idx)];
        std::string lname = l.name.empty() ? "lights[" + std::to_string(idx) + "]" : l.name;
        if (l.type == "directional") {
            warn(lname +
                 ": directional light skipped (ntraycer has no light at infinity; add an emitter "
                 "or a sky)");
            return;
        }
        Color c(1.f);
        if (l.color.size() >= 3) c = Color(float(l.color[0]), float(l.color[1]), float(l.color[2]));
        float r = opt_.light_radius;
        // glTF intensities are photometric (candela); ntraycer is radiometric, so divide by
        // 683 lm/W (the factor Blender's exporter multiplies by). A sphere of radius r and radiance
        // L emits 4 pi^2 r^2 L; a point light of radiant intensity I emits 4 pi I. Equal power:
        // L = I / (pi r^2).
        double radiant = l.intensity / 683.0;
        Color radiance = c * float(radiant / (kPi * r * r));
        if (!is_finite(radiance) || radiance.x < 0 || radiance.y < 0 || radiance.z < 0) {
            warn(lname + ": light intensity or colour is not valid; skipped");
            return;
        }
        ObjectDesc o;
        o.pointer = where;
        o.shape = SphereShape{Vec3(world * glm::vec4(0, 0, 0, 1)), r};
        o.material = uint32_t(out_.materials.size());
        out_.materials.push_back(
            {"light " + lname, where, Emissive{radiance, false, Color(0.f), -1}});
        out_.objects.push_back(std::move(o));
        out_.report.lights++;
        out_.report.materials.push_back(
            "light " + lname + " -> emissive sphere, radius " + format_number(r) + ", radiance " +
            format_number(radiance.x) + " " + format_number(radiance.y) + " " +
            format_number(radiance.z) + " (= intensity " + format_number(l.intensity) +
            " cd / 683 lm/W / (pi r^2), same power as the " + l.type + " light" +
            (l.type == "spot" ? "; spot cone ignored" : "") + ")");
    }

    void add_camera(const tinygltf::Node& n, const Mat4& world, const std::string& where) {
        if (n.camera < 0) return;
        if (size_t(n.camera) >= model_.cameras.size())
            fail(where + ".camera", "camera " + std::to_string(n.camera) + " does not exist");
        const tinygltf::Camera& c = model_.cameras[size_t(n.camera)];
        ImportedCamera ic;
        ic.name = !n.name.empty()
                      ? n.name
                      : (c.name.empty() ? "cameras[" + std::to_string(n.camera) + "]" : c.name);
        Vec3 pos(world * glm::vec4(0, 0, 0, 1));
        Vec3 fwd = glm::normalize(Vec3(world * glm::vec4(0, 0, -1, 0)));
        Vec3 up = glm::normalize(Vec3(world * glm::vec4(0, 1, 0, 0)));
        ic.camera.position = pos;
        ic.camera.look_at = pos + fwd;
        ic.camera.up = up;
        if (c.type == "orthographic") {
            ic.orthographic = true;
        } else {
            double yfov = c.perspective.yfov;
            if (!(yfov > 0) || !(yfov < kPi))
                fail("cameras[" + std::to_string(n.camera) + "].perspective.yfov",
                     "must be in (0, pi)");
            ic.camera.fov = float(yfov * 180.0 / kPi);
            ic.aspect = float(c.perspective.aspectRatio);
        }
        out_.cameras.push_back(ic);
        out_.report.cameras++;
    }

    /// Triangles a primitive holds, from its accessors' counts (an upper bound for strips and
    /// fans), without reading them.
    double primitive_triangles(const tinygltf::Primitive& p) const {
        auto count = [&](int a) {
            return a >= 0 && size_t(a) < model_.accessors.size()
                       ? double(model_.accessors[size_t(a)].count)
                       : 0.0;
        };
        auto pos = p.attributes.find("POSITION");
        const double n = p.indices >= 0              ? count(p.indices)
                         : pos != p.attributes.end() ? count(pos->second)
                                                     : 0.0;
        return p.mode == TINYGLTF_MODE_TRIANGLES || p.mode < 0 ? n / 3 : n;
    }

    /// Refuses, before anything is instantiated, a node graph whose instances would not fit in
    /// the memory limit. Nodes may share children (the graph is a DAG, and each path to a mesh
    /// is an instance of it), so a small file can ask for 2^40 copies: the counts are summed
    /// per node over its subtree, each node once. Cycles and missing nodes are refused here too.
    void check_instance_counts(const std::vector<int>& roots) {
        const size_t n = model_.nodes.size();
        std::vector<double> prims(n, 0.0), tris(n, 0.0);
        std::vector<char> state(n, 0);  // 0 unseen, 1 on the path, 2 counted
        std::function<void(int, const std::string&, int)> count =
            [&](int ni, const std::string& from, int depth) {
                if (ni < 0 || size_t(ni) >= n)
                    fail(from, "node " + std::to_string(ni) + " does not exist");
                const std::string where = "nodes[" + std::to_string(ni) + "]";
                if (state[size_t(ni)] == 2) return;
                if (state[size_t(ni)] == 1)
                    fail(where + ".children",
                         "the node hierarchy has a cycle through node " + std::to_string(ni));
                if (depth > 1000) fail(where, "the node hierarchy is deeper than 1000 levels");
                state[size_t(ni)] = 1;
                const tinygltf::Node& node = model_.nodes[size_t(ni)];
                double p = 0, t = 0;
                if (node.mesh >= 0 && size_t(node.mesh) < model_.meshes.size())
                    for (const auto& prim : model_.meshes[size_t(node.mesh)].primitives) {
                        p += 1;
                        t += primitive_triangles(prim);
                    }
                for (int c : node.children) {
                    count(c, where + ".children", depth + 1);
                    p += prims[size_t(c)];
                    t += tris[size_t(c)];
                }
                prims[size_t(ni)] = p;
                tris[size_t(ni)] = t;
                state[size_t(ni)] = 2;
            };
        double all_prims = 0, all_tris = 0;
        for (int r : roots) {
            count(r, "scenes.nodes", 0);
            all_prims += prims[size_t(r)];
            all_tris += tris[size_t(r)];
        }
        const double limit = memory_limit();
        const double bytes =
            all_prims * double(sizeof(ObjectDesc)) + all_tris * RenderScene::bytes_per_triangle();
        if (bytes > limit) {
            char msg[400];
            std::snprintf(msg, sizeof msg,
                          "the node graph instantiates %.4g mesh primitives with %.4g triangles "
                          "in all (nodes that share children repeat their meshes once per path): "
                          "an estimated %.3g GiB, over the memory limit of %.3g GiB "
                          "(--max-memory)",
                          all_prims, all_tris, bytes / (1 << 30), limit / (1 << 30));
            fail("nodes", msg);
        }
    }

    void traverse_scene() {
        std::vector<int> roots;
        if (!model_.scenes.empty()) {
            int si = model_.defaultScene >= 0 ? model_.defaultScene : 0;
            if (size_t(si) >= model_.scenes.size())
                fail("scene", "scene " + std::to_string(si) + " does not exist");
            roots = model_.scenes[size_t(si)].nodes;
        } else {
            std::vector<bool> child(model_.nodes.size(), false);
            for (const auto& n : model_.nodes)
                for (int c : n.children)
                    if (c >= 0 && size_t(c) < child.size()) child[size_t(c)] = true;
            for (size_t i = 0; i < child.size(); ++i)
                if (!child[i]) roots.push_back(int(i));
        }
        // Refuses missing nodes, cycles and hierarchies deeper than 1000 levels, so the walk
        // below meets none of them.
        check_instance_counts(roots);
        std::function<void(int, const Mat4&)> visit = [&](int ni, const Mat4& parent) {
            std::string where = "nodes[" + std::to_string(ni) + "]";
            const tinygltf::Node& n = model_.nodes[size_t(ni)];
            Mat4 world = parent * local_transform(n, where);
            if (n.mesh >= 0) {
                for (const Prim& p : mesh_prims(n.mesh, where)) {
                    ObjectDesc o;
                    o.pointer = where;
                    o.shape = MeshShape{p.data};
                    o.transform = world;
                    o.material = p.material;
                    out_.objects.push_back(std::move(o));
                }
                out_.report.instances++;
            }
            add_camera(n, world, where);
            add_light(n, world, where);
            for (int c : n.children) visit(c, world);
        };
        for (int r : roots) visit(r, Mat4(1.f));
    }

    std::string path_;
    ImportOptions opt_;
    tinygltf::Model model_;
    bool quantized_ = false;    ///< KHR_mesh_quantization: integer vertex attributes allowed
    size_t draco_prims_ = 0;    ///< primitives decoded from KHR_draco_mesh_compression
    size_t meshopt_views_ = 0;  ///< bufferViews decoded from EXT_meshopt_compression
    std::map<size_t, size_t> fallback_lengths_;  ///< meshopt fallback buffers' byteLength
    ImportedModel out_;
    std::map<int, std::vector<Prim>> meshes_;
    std::map<int, uint32_t> materials_;
    std::map<std::pair<int, bool>, int32_t> textures_;
    std::map<int, std::vector<unsigned char>> dense_;  ///< sparse accessors made dense
    std::map<uint32_t, int> normal_map_uv_;     ///< material -> texcoord set of its normal map
    bool generated_tangents_ = false;           ///< some primitive's tangents were generated
    bool file_tangents_ = false;                ///< some primitive has TANGENT
    size_t colored_prims_ = 0, uv1_prims_ = 0;  ///< primitives with COLOR_0, with TEXCOORD_1
    size_t morphed_meshes_ = 0;                 ///< meshes with morph targets
    const tinygltf::Mesh* mesh_counted_for_morph_ = nullptr;
    std::set<std::string> used_extensions_;      ///< extensions some material made use of
    std::map<int, std::string> image_refusals_;  ///< image index -> why it was not decoded
};

}  // namespace

ImportedModel load_gltf(const std::string& path, const ImportOptions& opt) {
    return GltfImporter(path, opt).run();
}

ImportedModel load_model(const std::string& path, const ImportOptions& opt) {
    const std::string ext = lower_extension(path);
    if (ext == ".gltf" || ext == ".glb") return load_gltf(path, opt);
    if (ext == ".obj") return load_obj(path, opt);
    throw SceneError(path + ": unknown model format \"" + ext + "\"; expected .gltf, .glb or .obj");
}

}  // namespace ntraycer
