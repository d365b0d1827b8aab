// Interrupts, checkpoints and resume; parts and their merge; memory estimates.
#include <doctest/doctest.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "ntraycer/io/atomic_file.h"
#include "ntraycer/io/image_module.h"
#include "ntraycer/io/image_output.h"
#include "ntraycer/io/texture_file.h"
#include "ntraycer/job/checkpoint.h"
#include "ntraycer/job/merge.h"
#include "ntraycer/job/part_file.h"
#include "ntraycer/job/render_job.h"
#include "ntraycer/render/metrics.h"
#include "test_util.h"

using namespace ntraycer;
namespace fs = std::filesystem;

namespace {

struct TmpDir {
    fs::path dir;
    TmpDir() {
        dir = fs::temp_directory_path() /
              ("nt-rel-" + std::to_string(::getpid()) + "-" + std::to_string(counter()++));
        fs::create_directories(dir);
    }
    ~TmpDir() {
        std::error_code ec;
        fs::remove_all(dir, ec);
    }
    std::string operator/(const std::string& f) const { return (dir / f).string(); }
    static int& counter() {
        static int c = 0;
        return c;
    }
};

struct Fixture {
    SceneDesc desc;
    RenderScene scene;
    RenderOptions opt;
    Camera cam;
    explicit Fixture(SceneDesc d, int w = 24, int h = 20, int spp = 40)
        : desc(std::move(d)),
          scene(RenderScene::build(desc)),
          opt(nt_test::options(w, h, spp, 6, 11, Integrator::Mis, 2)),
          cam(desc.camera, w, h) {}
    /// Pixels [x0, x1) x [y0, y1), samples [s0, s1), rendered (with first-hit layers if asked)
    /// and written as the part file dir/name, read back.
    Part part(const TmpDir& dir, const PartInfo& info, int x0, int y0, int x1, int y1, int s0,
              int s1, const std::string& name, bool first_hit = false) const {
        Film film(x1 - x0, y1 - y0, x0, y0, s0, first_hit);
        PassPolicy p;
        p.s_end = s1;
        RenderStats s;
        run_passes(scene, cam, opt, film, p, s, {});
        write_part(dir / name, film, info);
        return read_part(dir / name);
    }
};

bool same_state(const Film& a, const Film& b) {
    return a.samples() == b.samples() && a.sample_begin() == b.sample_begin() &&
           a.sums() == b.sums() && a.sums_sq() == b.sums_sq() && a.sums_even() == b.sums_even();
}

CheckpointInfo info_for(const RenderOptions& o) {
    return {"test", "hash", render_settings_key(o), o.width, o.height};
}

}  // namespace

TEST_CASE(
    "schedule: passes of 1, 1, 2, 4 ... chunk, then chunk, the chunk follows the image size") {
    CHECK(pass_chunk(512, 512) == 16);
    CHECK(pass_chunk(16, 16) == 256);
    CHECK(pass_chunk(8192, 8192) == 1);
    std::vector<int> ends;
    for (int d = 0; d < 100; d = next_pass_end(0, d, 100, 16))
        ends.push_back(next_pass_end(0, d, 100, 16));
    CHECK(ends == std::vector<int>{1, 2, 4, 8, 16, 32, 48, 64, 80, 96, 100});
    CHECK(next_pass_end(256, 256, 300, 16) == 257);  // a sample range starts its own schedule
}

TEST_CASE(
    "resume: a render stopped and resumed from checkpoints three times equals the "
    "uninterrupted one bit for bit") {
    Fixture f(load_scene_file(nt_test::src_path("scenes/cornell.json")));
    TmpDir tmp;
    PassPolicy policy;
    policy.s_end = f.opt.spp;
    RenderStats st;
    Film whole(f.opt.width, f.opt.height);
    run_passes(f.scene, f.cam, f.opt, whole, policy, st, {});
    REQUIRE(whole.samples() == 40);

    // Stop after 2 passes, then after 1 more, then 2 more, then run to the end; each time the
    // state goes through a checkpoint file.
    const std::string ck = tmp / "c.ntckpt";
    Film film(f.opt.width, f.opt.height);
    int stops = 0;
    for (int passes_before_stop : {2, 1, 2, 1000}) {
        std::atomic<bool> cancel{false};
        int passes = 0;
        JobControl control;
        control.cancel = &cancel;
        control.after_pass = [&](const Film&) {
            if (++passes == passes_before_stop) cancel = true;
        };
        RenderStats s2;
        JobOutcome out = run_passes(f.scene, f.cam, f.opt, film, policy, s2, control);
        write_checkpoint(ck, film, info_for(f.opt));
        CheckpointInfo back;
        film = read_checkpoint(ck, back);
        CHECK(back.settings == render_settings_key(f.opt));
        if (out.cancelled) ++stops;
    }
    CHECK(stops == 3);
    CHECK(same_state(film, whole));
    CHECK(film.pixels() == whole.pixels());

    SUBCASE("extending a finished render to more samples equals rendering them at once") {
        Fixture g(load_scene_file(nt_test::src_path("scenes/cornell.json")));
        PassPolicy more;
        more.s_end = 80;
        Film direct(f.opt.width, f.opt.height);
        RenderStats s3;
        run_passes(f.scene, f.cam, f.opt, direct, more, s3, {});
        Film extended = film;  // 40 samples; 40 is not on the schedule of 80 (chunk 256)
        run_passes(f.scene, f.cam, f.opt, extended, more, s3, {});
        // Different pass boundaries: the double sums may differ in the last bits only.
        for (size_t i = 0; i < direct.sums().size(); ++i)
            CHECK(extended.sums()[i] == doctest::Approx(direct.sums()[i]).epsilon(1e-12));
    }
}

TEST_CASE("cancel: a pass cancelled before it starts leaves the film as it was") {
    Fixture f(load_scene_file(nt_test::src_path("scenes/cornell.json")));
    Film film(f.opt.width, f.opt.height);
    RenderStats st;
    REQUIRE(render_pass(f.scene, f.cam, f.opt, film, 4, st));
    std::vector<double> before = film.sums();
    std::atomic<bool> cancel{true};
    CHECK_FALSE(render_pass(f.scene, f.cam, f.opt, film, 8, st, nullptr, &cancel));
    CHECK(film.samples() == 4);
    CHECK(film.sums() == before);
}

TEST_CASE("checkpoint: truncated, corrupted and foreign files are refused with the reason") {
    Fixture f(load_scene_file(nt_test::src_path("scenes/cornell.json")), 8, 6, 4);
    TmpDir tmp;
    Film film(8, 6);
    RenderStats st;
    render_pass(f.scene, f.cam, f.opt, film, 4, st);
    const std::string ck = tmp / "c.ntckpt";
    write_checkpoint(ck, film, info_for(f.opt));
    std::ifstream in(ck, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    auto message_for = [&](const std::string& content) {
        const std::string p = tmp / "bad.ntckpt";
        std::ofstream(p, std::ios::binary) << content;
        CheckpointInfo ci;
        try {
            read_checkpoint(p, ci);
        } catch (const IoError& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    CHECK(message_for(bytes.substr(0, bytes.size() - 100)).find("truncated") != std::string::npos);
    std::string flipped = bytes;
    flipped[flipped.size() / 2] ^= 0x10;
    CHECK(message_for(flipped).find("checksum") != std::string::npos);
    CHECK(message_for("PNG\n" + bytes).find("signature") != std::string::npos);
    std::string huge = bytes;
    size_t at = huge.find("\"width\":8");
    REQUIRE(at != std::string::npos);
    huge.replace(at, 9, "\"width\":99999999");
    CHECK(message_for(huge).find("\"width\" missing or outside") != std::string::npos);
    CHECK(message_for("").find("signature") != std::string::npos);
    CheckpointInfo ci;
    CHECK_THROWS_AS(read_checkpoint(tmp / "none.ntckpt", ci), IoError);
    // One flipped byte anywhere is refused: in the header line (after the signature), in each
    // of the three arrays of sums (first, middle and last byte of each, so that a checksum
    // that leaves out a block or the end of one is caught) and in the stored checksum itself.
    const size_t body = bytes.find('\n', 8) + 1, block = (bytes.size() - body - 8) / 3;
    REQUIRE(block == size_t(8 * 6 * 3) * sizeof(double));
    std::vector<size_t> at_bytes = {8, body - 2, bytes.size() - 8, bytes.size() - 1};
    for (size_t k = 0; k < 3; ++k)
        for (size_t off : {size_t(0), block / 2, block - 1})
            at_bytes.push_back(body + k * block + off);
    for (size_t pos : at_bytes) {
        std::string one = bytes;
        one[pos] ^= 0x01;
        INFO("byte " << pos << " of " << bytes.size() << " flipped");
        const std::string m = message_for(one);
        CHECK(!m.empty());
        if (pos > body) CHECK(m.find("checksum") != std::string::npos);
    }
}

TEST_CASE(
    "merge: region parts equal the whole render bit for bit, sample parts agree within "
    "3 float roundings") {
    Fixture f(nt_test::diffuse_cornell(), 20, 16, 16);
    TmpDir tmp;
    PassPolicy policy;
    policy.s_end = 16;
    RenderStats st;
    Film whole(20, 16);
    run_passes(f.scene, f.cam, f.opt, whole, policy, st, {});
    const std::vector<float> ref = whole.pixels();
    PartInfo pi{"test", "hash", "scene", render_settings_key(f.opt), 20, 16};
    auto part = [&](int x0, int y0, int x1, int y1, int s0, int s1, const std::string& name) {
        return f.part(tmp, pi, x0, y0, x1, y1, s0, s1, name);
    };
    // Regions: an L-shaped split of uneven rectangles.
    std::vector<Part> regions = {part(0, 0, 7, 16, 0, 16, "a.exr"),
                                 part(7, 0, 20, 5, 0, 16, "b.exr"),
                                 part(7, 5, 20, 16, 0, 16, "c.exr")};
    MergeResult m = merge_parts(regions);
    CHECK(m.rgb == ref);
    CHECK(m.warnings.empty());
    // Samples: [0, 5), [5, 16). The merge weights the float means by sample counts; each
    // mean and the merged value are rounded to float once (relative 2^-24 each) and the single
    // render's mean once: all samples are >= 0, so |merged - whole| <= 3 * 2^-24 * value.
    std::vector<Part> ranges = {part(0, 0, 20, 16, 0, 5, "s0.exr"),
                                part(0, 0, 20, 16, 5, 16, "s1.exr")};
    MergeResult ms = merge_parts(ranges);
    int differ = 0;
    double worst = 0;
    for (size_t i = 0; i < ref.size(); ++i) {
        double bound = 3.0 * std::ldexp(1.0, -24) * std::max(ref[i], ms.rgb[i]) + 1e-38;
        double d = std::abs(double(ms.rgb[i]) - ref[i]);
        differ += d > 0;
        worst = std::max(worst, d / std::max(1e-30, double(ref[i])));
        CHECK(d <= bound);
    }
    INFO(differ << " of " << ref.size() << " values differ; worst relative " << worst);
    CHECK(ms.min_spp == 16);
    CHECK(ms.outliers.empty());

    SUBCASE("overlap, holes, mismatched provenance and a tampered part") {
        CHECK_THROWS_WITH_AS(merge_parts({ranges[0], ranges[0]}),
                             doctest::Contains("both hold samples [0, 5)"), IoError);
        CHECK_THROWS_WITH_AS(merge_parts({regions[0], regions[1]}),
                             doctest::Contains("pixels have no samples"), IoError);
        Part other = ranges[1];
        other.info.scene_hash = "different";
        CHECK_THROWS_WITH_AS(merge_parts({ranges[0], other}), doctest::Contains("different scene"),
                             IoError);
        other = ranges[1];
        other.info.version = "0.0";
        CHECK_THROWS_WITH_AS(merge_parts({ranges[0], other}),
                             doctest::Contains("different ntraycer version"), IoError);
        // One-sample parts have no variance estimate: not checked, never flagged.
        MergeResult ones =
            merge_parts({part(0, 0, 20, 16, 0, 1, "o0.exr"), part(0, 0, 20, 16, 1, 2, "o1.exr")});
        CHECK(ones.outliers.empty());
        REQUIRE(ones.checked.size() == 2);
        CHECK(ones.checked[0].find("not checked") != std::string::npos);
        Part late = part(0, 0, 20, 16, 20, 30, "late.exr");
        MergeResult gap = merge_parts({ranges[0], late});
        REQUIRE(gap.warnings.size() == 1);
        CHECK(gap.warnings[0].find("samples [5, 20)") != std::string::npos);
    }
}

TEST_CASE("parts: a part 50% too bright is flagged beyond 5 sigma, honest parts are not") {
    // A node with a broken build: its part of 64x48 pixels x 16 samples is scaled by 1.5.
    // Under the null hypothesis z is at most standard normal (the channel bound overstates the
    // standard error), so P(|z| > 5) < 6e-7 per part for the honest pair.
    Fixture f(nt_test::diffuse_cornell(), 64, 48, 32);
    TmpDir tmp;
    PartInfo pi{"test", "hash", "scene", render_settings_key(f.opt), 64, 48};
    std::vector<Part> parts;
    for (int k = 0; k < 2; ++k) {
        std::string name = "p";
        name += std::to_string(k);
        name += ".exr";
        parts.push_back(f.part(tmp, pi, 0, 0, 64, 48, 16 * k, 16 * k + 16, name));
    }
    MergeResult honest = merge_parts(parts);
    for (const auto& c : honest.checked) MESSAGE(c);
    CHECK(honest.checked.size() == 2);
    CHECK(honest.outliers.empty());
    for (float& v : parts[1].rgb) v *= 1.5f;
    MergeResult bad = merge_parts(parts);
    for (const auto& c : bad.checked) MESSAGE(c);
    REQUIRE(bad.outliers.size() == 2);  // each side differs from the other
    CHECK(bad.outliers[1].z > 5);
    CHECK(bad.outliers[1].mean > bad.outliers[1].others);
}

TEST_CASE("memory: the build estimate bounds what the build uses and grows with instancing") {
    SceneDesc d = load_scene_file(nt_test::src_path("scenes/imported.json"));
    RenderScene s = RenderScene::build(d);
    size_t prims = 0;
    double est = RenderScene::estimate_build_bytes(d, &prims);
    CHECK(prims == s.primitive_count());
    CHECK(est >= double(s.memory_bytes()));
    CHECK(est < 4.0 * double(s.memory_bytes()));
    SceneDesc many = d;
    for (int k = 0; k < 9; ++k)
        for (const auto& o : d.objects) many.objects.push_back(o);
    CHECK(RenderScene::estimate_build_bytes(many) == doctest::Approx(10 * est).epsilon(0.01));
}

TEST_CASE("images: a file that declares more values than the limit is refused before allocation") {
    // A PFM header claiming 100000 x 100000 RGB pixels (3e10 floats, 120 GB) and no data.
    const auto dir = std::filesystem::temp_directory_path();
    const std::string huge = (dir / "nt_test_huge_header.pfm").string();
    {
        std::ofstream f(huge, std::ios::binary);
        f << "PF\n100000 100000\n-1.0\n";
    }
    int w = 0, h = 0;
    std::string msg;
    try {
        read_image(huge, w, h);
    } catch (const IoError& e) {
        msg = e.what();
    }
    INFO(msg);
    CHECK(msg.find(huge) != std::string::npos);
    CHECK(msg.find("unsupported image size 100000x100000") != std::string::npos);
    CHECK_THROWS_AS(load_texture_file(huge, false), IoError);
    // A small image of the same format still reads.
    const std::string small = (dir / "nt_test_small.pfm").string();
    write_image(small, std::vector<float>(2 * 3 * 3, 0.5f), 2, 3, ImageMetadata{});
    std::vector<float> px = read_image(small, w, h);
    CHECK(w == 2);
    CHECK(h == 3);
    CHECK(px[0] == 0.5f);
    std::filesystem::remove(huge);
    std::filesystem::remove(small);
}

TEST_CASE(
    "images: .exr through the OpenEXR module keeps windows, channels, metadata and pixels, "
    "as OpenImageIO reads them") {
    const std::string path =
        (std::filesystem::temp_directory_path() / "nt_test_module.exr").string();
    ImageData img;
    img.width = 4;
    img.height = 2;
    img.channels = 5;
    img.x = 3;
    img.y = 5;
    img.full_width = 10;
    img.full_height = 8;
    img.channel_names = {"R", "G", "B", "samples", "variance.R"};
    for (int i = 0; i < 4 * 2 * 5; ++i) img.f32.push_back(0.25f * float(i) - 1.f);
    img.set("ntraycer:part", 1);
    img.set("ntraycer:render_seconds", 1.5f);
    img.set("ntraycer:settings", std::string("width=10 height=8"));
    img.set("oiio:ColorSpace", std::string("Linear"));  // a hint, not written
    std::vector<unsigned char> bytes;
    REQUIRE(image_module(path).write(path, img, bytes) == "");
    write_file_atomically(path, bytes.data(), bytes.size());
    for (const char* reader : {"any.exr", "any.png"}) {  // the OpenEXR module, then OpenImageIO
        INFO("read through the module for " << reader);
        ImageData back;
        REQUIRE(image_module(reader).read(path, false, 1e9, back) == "");
        CHECK(back.width == 4);
        CHECK(back.height == 2);
        CHECK(back.x == 3);
        CHECK(back.y == 5);
        CHECK(back.full_width == 10);
        CHECK(back.full_height == 8);
        REQUIRE(back.channels == 5);
        CHECK(back.channel_names[0] == "R");
        CHECK(back.channel_names[1] == "G");
        CHECK(back.channel_names[2] == "B");
        int mismatches = 0;
        for (int c = 0; c < 5; ++c) {
            const int k = back.channel_index(img.channel_names[size_t(c)]);
            REQUIRE(k >= 0);
            for (int p = 0; p < 8; ++p)
                mismatches += back.f32[size_t(p * 5 + k)] != img.f32[size_t(p * 5 + c)];
        }
        CHECK(mismatches == 0);
        CHECK(back.get_int("ntraycer:part", 0) == 1);
        CHECK(back.get_float("ntraycer:render_seconds", 0.f) == 1.5f);
        CHECK(back.get_string("ntraycer:settings") == "width=10 height=8");
        ImageData small;
        CHECK(image_module(reader).read(path, false, 39, small).find("unsupported image size") !=
              std::string::npos);
    }
    std::filesystem::remove(path);
}

namespace {

/// Renders `spp` samples into a film with first-hit layers (and one without, to compare).
std::pair<Film, Film> render_with_layers(const SceneDesc& d, int w, int h, int spp) {
    RenderScene scene = RenderScene::build(d);
    RenderOptions opt = nt_test::options(w, h, spp, 8, 5, Integrator::Mis, 2);
    Camera cam(d.camera, w, h);
    Film plain(w, h), layered(w, h, 0, 0, 0, true);
    RenderStats st;
    render_pass(scene, cam, opt, plain, spp, st);
    render_pass(scene, cam, opt, layered, spp, st);
    return {std::move(plain), std::move(layered)};
}

}  // namespace

TEST_CASE("aov: a plane's albedo, normal and distance are exact, and the image is unchanged") {
    // The camera 3 units in front of a plane that fills the view: every sample hits it.
    SceneDesc d = nt_test::scene_from(R"({ "version": 1,
      "camera": { "type": "pinhole", "position": [0, 0, 3], "look_at": [0, 0, 0], "fov": 30 },
      "background": { "type": "constant", "color": [1, 1, 1] },
      "materials": { "m": { "type": "lambertian", "albedo": [0.2, 0.5, 0.7] } },
      "objects": [ { "type": "quad", "origin": [-10, -10, 0], "u": [20, 0, 0], "v": [0, 20, 0],
                     "material": "m" } ] })");
    auto [plain, layered] = render_with_layers(d, 12, 10, 16);
    CHECK(plain.sums() == layered.sums());  // the layers change no sample
    CHECK(plain.sums_sq() == layered.sums_sq());
    // Farthest first hit: the image corner's ray, 15 degrees off axis vertically at most.
    const double far = 3.0 / std::cos(std::atan(std::hypot(1.2, 1.0) * std::tan(15.0 * kPi / 180)));
    for (int y = 0; y < 10; ++y)
        for (int x = 0; x < 12; ++x) {
            INFO("pixel " << x << ", " << y);
            const Color a = layered.albedo(x, y);
            CHECK(a.x == 0.2f);
            CHECK(a.y == 0.5f);
            CHECK(a.z == 0.7f);
            const Vec3 n = layered.normal(x, y);
            CHECK((n.x == 0.f && n.y == 0.f && n.z == 1.f));
            CHECK(layered.depth(x, y) >= 3.f);
            CHECK(layered.depth(x, y) <= far * (1 + 1e-6));
        }
}

TEST_CASE("aov: glass shows what lies behind it, the background has no normal and no distance") {
    // A glass ball before a grey wall that covers the middle of the view; around it the
    // constant background (0.3).
    SceneDesc d = nt_test::scene_from(R"({ "version": 1,
      "camera": { "type": "pinhole", "position": [0, 0, 3], "look_at": [0, 0, 0], "fov": 40 },
      "background": { "type": "constant", "color": [0.3, 0.3, 0.3] },
      "materials": { "grey": { "type": "lambertian", "albedo": [0.5, 0.5, 0.5] },
                     "glass": { "type": "dielectric", "ior": 1.5 } },
      "objects": [ { "type": "quad", "origin": [-1, -1, -2], "u": [2, 0, 0], "v": [0, 2, 0],
                     "material": "grey" },
                   { "type": "sphere", "center": [0, 0, 0], "radius": 0.5, "material": "glass" } ] })");
    auto [plain, layered] = render_with_layers(d, 33, 33, 64);
    (void)plain;
    // The centre pixel: the ball's front (distance 2.5, normal towards the camera); its albedo
    // is the wall's seen through it, except for the few samples the glass reflects (Fresnel
    // about 4 % head-on) towards the camera's side, where the background shows.
    const Color a = layered.albedo(16, 16);
    CHECK(a.x > 0.4f);
    CHECK(a.x < 0.55f);
    CHECK(layered.depth(16, 16) == doctest::Approx(2.5).epsilon(1e-3));
    CHECK(layered.normal(16, 16).z > 0.95f);
    // A corner pixel sees the background only.
    CHECK(layered.albedo(0, 0).x == 0.3f);
    CHECK(layered.normal(0, 0) == Vec3(0.f));
    CHECK(std::isinf(layered.depth(0, 0)));
}

TEST_CASE("aov: first-hit layers merge from parts exactly and survive a checkpoint") {
    Fixture f(nt_test::diffuse_cornell(), 20, 16, 16);
    TmpDir tmp;
    PassPolicy policy;
    policy.s_end = 16;
    RenderStats st;
    Film whole(20, 16, 0, 0, 0, true);
    run_passes(f.scene, f.cam, f.opt, whole, policy, st, {});
    PartInfo pi{"test", "hash", "scene", render_settings_key(f.opt), 20, 16};
    pi.aovs = "albedo,normal,depth";
    auto part = [&](int x0, int y0, int x1, int y1, int s0, int s1, const std::string& name) {
        return f.part(tmp, pi, x0, y0, x1, y1, s0, s1, name, true);
    };
    auto layer = [&](const Film& film, int x, int y, int k) {
        const Color a = film.albedo(x, y);
        const Vec3 n = film.normal(x, y);
        const float v[7] = {a.x, a.y, a.z, n.x, n.y, n.z, film.depth(x, y)};
        return v[k];
    };
    // Regions: every pixel comes from one part, so the merged layers are the whole render's.
    MergeResult m =
        merge_parts({part(0, 0, 7, 16, 0, 16, "a.exr"), part(7, 0, 20, 16, 0, 16, "b.exr")});
    REQUIRE(m.first_hit.size() == 20 * 16 * 7);
    CHECK(m.aovs == "albedo,normal,depth");
    int differ = 0;
    for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 20; ++x)
            for (int k = 0; k < 7; ++k)
                differ += m.first_hit[(y * 20 + x) * 7 + k] != layer(whole, x, y, k);
    CHECK(differ == 0);
    // Samples [0, 5) and [5, 16): the nearest distance exactly, the means within rounding.
    MergeResult ms =
        merge_parts({part(0, 0, 20, 16, 0, 5, "s0.exr"), part(0, 0, 20, 16, 5, 16, "s1.exr")});
    for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 20; ++x) {
            CHECK(ms.first_hit[(y * 20 + x) * 7 + 6] == layer(whole, x, y, 6));
            for (int k = 0; k < 6; ++k)
                CHECK(std::abs(ms.first_hit[(y * 20 + x) * 7 + k] - layer(whole, x, y, k)) <=
                      1e-6f);
        }
    // Parts with and without layers do not merge.
    Film bare(20, 16, 0, 0, 16);
    PassPolicy p2;
    p2.s_end = 20;
    run_passes(f.scene, f.cam, f.opt, bare, p2, st, {});
    PartInfo bare_info = pi;
    bare_info.aovs = "";
    write_part(tmp / "bare.exr", bare, bare_info);
    CHECK_THROWS_WITH_AS(merge_parts({read_part(tmp / "s0.exr"), read_part(tmp / "bare.exr")}),
                         doctest::Contains("different --aov layers"), IoError);
    // A checkpoint keeps the layers' exact state.
    CheckpointInfo ci{"test", "hash", render_settings_key(f.opt), 20, 16};
    write_checkpoint(tmp / "c.ntckpt", whole, ci);
    CheckpointInfo back;
    Film resumed = read_checkpoint(tmp / "c.ntckpt", back);
    CHECK(back.first_hit);
    CHECK(resumed.aux() == whole.aux());
    CHECK(same_state(resumed, whole));
}

TEST_CASE("adaptive: stopped pixels meet the threshold, and regions and resumes stay exact") {
    // The diffuse Cornell box, 24x20, up to 256 spp, pixels stopping at 5 % estimated relative
    // error after 16 samples.
    Fixture f(nt_test::diffuse_cornell(), 24, 20, 256);
    f.opt.adaptive_threshold = 0.05;
    f.opt.adaptive_min_spp = 16;
    PassPolicy policy;
    policy.s_end = 256;
    RenderStats st;
    Film whole(24, 20);
    run_passes(f.scene, f.cam, f.opt, whole, policy, st, {});
    REQUIRE(whole.adaptive());
    size_t stopped = 0;
    for (int y = 0; y < 20; ++y)
        for (int x = 0; x < 24; ++x) {
            const int n = whole.count(x, y);
            CHECK(n >= 16);
            // Still sampled at the end: every sample of the cap; stopped: fewer or as many.
            if (!whole.done(x, y)) CHECK(n == 256);
            stopped += whole.done(x, y);
        }
    INFO(stopped << " of 480 pixels stopped");
    CHECK(stopped > 100);
    CHECK(stopped < 480);
    CHECK(st.samples < 480ull * 256);
    // The stopped pixels' true error, against a 4096-spp reference: their mean relMSE is at
    // most about the threshold squared. The sample-variance estimate treats samples as
    // independent, so with the Sobol sampler, whose error falls faster, it is conservative
    // (0.00097 here); a quarter of the threshold squared would mean pixels stop far too late.
    RenderOptions ro = f.opt;
    ro.adaptive_threshold = 0;
    ro.spp = 4096;
    ro.seed = 777;
    RenderStats rs;
    const Film ref = render(f.scene, f.cam, ro, rs);
    double err = 0;
    for (int y = 0; y < 20; ++y)
        for (int x = 0; x < 24; ++x) {
            if (!whole.done(x, y)) continue;
            const Color m = whole.mean(x, y), r = ref.mean(x, y);
            for (int c = 0; c < 3; ++c)
                err += (double(m[c]) - r[c]) * (double(m[c]) - r[c]) /
                       (double(r[c]) * r[c] + kRelMseEpsilon) / 3.0;
        }
    err /= double(stopped);
    MESSAGE("stopped pixels: mean true relMSE " << err << " (threshold^2 = 0.0025)");
    CHECK(err < 0.0025 * 1.6);
    CHECK(err > 0.0025 / 4);

    // Two region parts decide pixel by pixel as the whole render does: merged, bit for bit.
    TmpDir tmp;
    PartInfo pi{"test", "hash", "scene", render_settings_key(f.opt), 24, 20};
    auto region = [&](int y0, int y1, const std::string& name) {
        return f.part(tmp, pi, 0, y0, 24, y1, 0, 256, name);
    };
    MergeResult m = merge_parts({region(0, 9, "top.exr"), region(9, 20, "bottom.exr")});
    CHECK(m.rgb == whole.pixels());
    CHECK(m.warnings.empty());

    // Interrupted after 32 samples, checkpointed, resumed: the same film as the whole run.
    Film first(24, 20);
    PassPolicy p32 = policy;
    p32.s_end = 32;
    RenderStats s1;
    run_passes(f.scene, f.cam, f.opt, first, p32, s1, {});
    CheckpointInfo ci{"test", "hash", render_settings_key(f.opt), 24, 20};
    write_checkpoint(tmp / "a.ntckpt", first, ci);
    CheckpointInfo back;
    Film resumed = read_checkpoint(tmp / "a.ntckpt", back);
    CHECK(resumed.counts() == first.counts());
    RenderStats s2;
    run_passes(f.scene, f.cam, f.opt, resumed, policy, s2, {});
    CHECK(same_state(resumed, whole));
    CHECK(resumed.counts() == whole.counts());
}
