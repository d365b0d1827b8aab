#pragma once
// Readers and writers of the ray-benchmark exchange formats (little-endian):
//   NTMESH1: "NTMESH1\0", u64 nv, u64 nt, nv x f32[3] positions, nt x u32[3] indices
//   NTRAYS1: "NTRAYS1\0", u64 count, count x f32[8] (ox oy oz dx dy dz tnear tfar)
//   NTHITS1: "NTHITS1\0", u64 count, count x {u32 flags, f32 t, u32 primID}
// Sizes and indices read from a file are checked before use.
#include <array>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace ntbench {

struct Mesh {
    std::vector<std::array<float, 3>> positions;
    std::vector<std::array<uint32_t, 3>> triangles;
};
struct RayRec {
    float o[3], d[3], tnear, tfar;
};
struct HitRec {
    uint32_t flags;
    float t;
    uint32_t prim;
};
static_assert(sizeof(RayRec) == 32 && sizeof(HitRec) == 12, "packed record sizes");

inline uint64_t file_size(std::ifstream& in) {
    auto here = in.tellg();
    in.seekg(0, std::ios::end);
    auto end = in.tellg();
    in.seekg(here);
    return uint64_t(end);
}

inline void read_magic(std::ifstream& in, const char* magic, const std::string& path) {
    char m[8];
    if (!in.read(m, 8) || std::memcmp(m, magic, 8) != 0)
        throw std::runtime_error(path + ": not an " + std::string(magic) + " file (bad magic)");
}

inline uint64_t read_u64(std::ifstream& in, const std::string& path) {
    uint64_t v;
    if (!in.read(reinterpret_cast<char*>(&v), 8))
        throw std::runtime_error(path + ": truncated header");
    return v;
}

inline Mesh read_mesh(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error(path + ": cannot open");
    uint64_t size = file_size(in);
    read_magic(in, "NTMESH1", path);
    uint64_t nv = read_u64(in, path), nt = read_u64(in, path);
    if (nv > (1ull << 32) || nt > (1ull << 31) || 24 + nv * 12 + nt * 12 != size)
        throw std::runtime_error(
            path + ": header says " + std::to_string(nv) + " vertices and " + std::to_string(nt) +
            " triangles, which does not match the file size " + std::to_string(size));
    Mesh m;
    m.positions.resize(nv);
    m.triangles.resize(nt);
    in.read(reinterpret_cast<char*>(m.positions.data()), std::streamsize(nv * 12));
    in.read(reinterpret_cast<char*>(m.triangles.data()), std::streamsize(nt * 12));
    if (!in) throw std::runtime_error(path + ": truncated data");
    for (uint64_t i = 0; i < nt; ++i)
        for (uint32_t k : m.triangles[i])
            if (k >= nv)
                throw std::runtime_error(path + ": triangle " + std::to_string(i) +
                                         " uses vertex " + std::to_string(k) + " of " +
                                         std::to_string(nv));
    return m;
}

inline std::vector<RayRec> read_rays(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error(path + ": cannot open");
    uint64_t size = file_size(in);
    read_magic(in, "NTRAYS1", path);
    uint64_t n = read_u64(in, path);
    if (n > (size - 16) / 32 || 16 + n * 32 != size)
        throw std::runtime_error(path + ": header says " + std::to_string(n) +
                                 " rays, which does not match the file size");
    std::vector<RayRec> r(n);
    if (!in.read(reinterpret_cast<char*>(r.data()), std::streamsize(n * 32)))
        throw std::runtime_error(path + ": truncated data");
    return r;
}

template <typename T>
inline void write_records(const std::string& path, const char* magic, const T* data, uint64_t n,
                          size_t bytes) {
    std::ofstream out(path, std::ios::binary);
    out.write(magic, 8);
    out.write(reinterpret_cast<const char*>(&n), 8);
    out.write(reinterpret_cast<const char*>(data), std::streamsize(bytes));
    if (!out) throw std::runtime_error(path + ": write failed");
}

inline void write_mesh(const std::string& path, const Mesh& m) {
    std::ofstream out(path, std::ios::binary);
    uint64_t nv = m.positions.size(), nt = m.triangles.size();
    out.write("NTMESH1\0", 8);
    out.write(reinterpret_cast<const char*>(&nv), 8);
    out.write(reinterpret_cast<const char*>(&nt), 8);
    out.write(reinterpret_cast<const char*>(m.positions.data()), std::streamsize(nv * 12));
    out.write(reinterpret_cast<const char*>(m.triangles.data()), std::streamsize(nt * 12));
    if (!out) throw std::runtime_error(path + ": write failed");
}
inline void write_rays(const std::string& path, const std::vector<RayRec>& r) {
    write_records(path, "NTRAYS1\0", r.data(), r.size(), r.size() * sizeof(RayRec));
}
inline void write_hits(const std::string& path, const std::vector<HitRec>& h) {
    write_records(path, "NTHITS1\0", h.data(), h.size(), h.size() * sizeof(HitRec));
}

}  // namespace ntbench
