// Benchmark exchange formats: round trips, and sizes or indices from a file are never trusted.
#include <doctest/doctest.h>
#include <unistd.h>

#include <filesystem>

#include "../../bench/ntformats.h"

TEST_CASE("bench formats: NTMESH1 and NTRAYS1 round-trip, bad headers and indices are rejected") {
    namespace fs = std::filesystem;
    fs::path dir = fs::temp_directory_path() / ("nt_formats_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    ntbench::Mesh m;
    m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    m.triangles = {{0, 1, 2}};
    ntbench::write_mesh((dir / "m.bin").string(), m);
    ntbench::Mesh back = ntbench::read_mesh((dir / "m.bin").string());
    CHECK(back.positions == m.positions);
    CHECK(back.triangles == m.triangles);
    std::vector<ntbench::RayRec> rays = {{{0, 0, 1}, {0, 0, -1}, 0.f, 10.f}};
    ntbench::write_rays((dir / "r.bin").string(), rays);
    CHECK(ntbench::read_rays((dir / "r.bin").string()).size() == 1);
    // A triangle that names a vertex past the end.
    m.triangles = {{0, 1, 3}};
    ntbench::write_mesh((dir / "bad_index.bin").string(), m);
    CHECK_THROWS_WITH(ntbench::read_mesh((dir / "bad_index.bin").string()),
                      doctest::Contains("uses vertex 3 of 3"));
    // A header that claims more rays than the file holds.
    {
        std::fstream f((dir / "r.bin").string(), std::ios::in | std::ios::out | std::ios::binary);
        f.seekp(8);
        uint64_t huge = 1ull << 40;
        f.write(reinterpret_cast<const char*>(&huge), 8);
    }
    CHECK_THROWS_WITH(ntbench::read_rays((dir / "r.bin").string()),
                      doctest::Contains("does not match the file size"));
    CHECK_THROWS_WITH(ntbench::read_mesh((dir / "r.bin").string()), doctest::Contains("bad magic"));
    fs::remove_all(dir);
}
