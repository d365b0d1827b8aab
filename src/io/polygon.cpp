#include "ntraycer/io/polygon.h"

#include <cmath>

namespace ntraycer {

namespace {

double cross2(const glm::dvec2& a, const glm::dvec2& b, const glm::dvec2& c) {
    return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}

/// Whether q lies strictly inside the counter-clockwise triangle (a, b, c).
bool strictly_inside(const glm::dvec2& a, const glm::dvec2& b, const glm::dvec2& c,
                     const glm::dvec2& q) {
    return cross2(a, b, q) > 0 && cross2(b, c, q) > 0 && cross2(c, a, q) > 0;
}

void fan(const std::vector<uint32_t>& ring, std::vector<uint32_t>& out) {
    for (size_t k = 2; k < ring.size(); ++k) out.insert(out.end(), {ring[0], ring[k - 1], ring[k]});
}

}  // namespace

bool triangulate_polygon(const std::vector<Vec3>& p, std::vector<uint32_t>& out) {
    const size_t n = p.size();
    if (n < 3) return false;
    std::vector<uint32_t> ring(n);
    for (size_t i = 0; i < n; ++i) ring[i] = uint32_t(i);
    if (n == 3) {
        fan(ring, out);
        return true;
    }
    // Newell's normal, then the polygon in the plane of the two other axes, counter-clockwise.
    glm::dvec3 nn(0.0);
    for (size_t i = 0; i < n; ++i) {
        const glm::dvec3 a(p[i]), b(p[(i + 1) % n]);
        nn += glm::dvec3((a.y - b.y) * (a.z + b.z), (a.z - b.z) * (a.x + b.x),
                         (a.x - b.x) * (a.y + b.y));
    }
    if (!(glm::length(nn) > 0.0)) {  // no area: degenerate, or a figure eight
        fan(ring, out);
        return false;
    }
    const glm::dvec3 an = glm::abs(nn);
    const int drop = an.x >= an.y && an.x >= an.z ? 0 : an.y >= an.z ? 1 : 2;
    const int u = (drop + 1) % 3, v = (drop + 2) % 3;
    const double sign = nn[drop] < 0 ? -1.0 : 1.0;
    std::vector<glm::dvec2> q(n);
    for (size_t i = 0; i < n; ++i) q[i] = glm::dvec2(double(p[i][u]), sign * double(p[i][v]));
    // Convex: every corner turns left, and the turns add up to one full turn (a star drawn
    // in one stroke turns left everywhere too, twice around).
    bool convex = true;
    double turning = 0;
    for (size_t i = 0; i < n && convex; ++i) {
        const glm::dvec2 e0 = q[(i + 1) % n] - q[i], e1 = q[(i + 2) % n] - q[(i + 1) % n];
        convex = e0.x * e1.y - e0.y * e1.x >= 0;
        turning += std::atan2(e0.x * e1.y - e0.y * e1.x, glm::dot(e0, e1));
    }
    convex = convex && std::abs(turning - 2 * M_PI) < 0.5;
    if (convex) {
        fan(ring, out);
        return true;
    }
    if (n > kMaxEarClipVertices) {
        fan(ring, out);
        return false;
    }
    // Ear clipping: a vertex is an ear where its corner turns left and no other vertex of the
    // remaining polygon lies inside the triangle it cuts off.
    std::vector<uint32_t> prev(n), next(n);
    for (size_t i = 0; i < n; ++i) {
        prev[i] = uint32_t((i + n - 1) % n);
        next[i] = uint32_t((i + 1) % n);
    }
    size_t left = n;
    uint32_t i = 0;
    size_t since_ear = 0;  // vertices tried since the last ear
    while (left > 3) {
        const uint32_t a = prev[i], c = next[i];
        bool ear = cross2(q[a], q[i], q[c]) > 0;
        for (uint32_t k = next[c]; ear && k != a; k = next[k])
            ear = !strictly_inside(q[a], q[i], q[c], q[k]);
        if (ear) {
            out.insert(out.end(), {a, i, c});
            next[a] = c;
            prev[c] = a;
            --left;
            since_ear = 0;
            i = c;
            continue;
        }
        i = next[i];
        if (++since_ear > left) {  // a whole turn without an ear: fan what is left
            std::vector<uint32_t> rest;
            uint32_t k = i;
            for (size_t m = 0; m < left; ++m, k = next[k]) rest.push_back(k);
            fan(rest, out);
            return false;
        }
    }
    out.insert(out.end(), {prev[i], i, next[i]});
    return true;
}

}  // namespace ntraycer
