#include "svg_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace ntraycer {

namespace {

// Colour-blind-safe palette (Okabe and Ito).
const char* const kPalette[] = {"#0072B2", "#D55E00", "#009E73", "#CC79A7",
                                "#E69F00", "#56B4E9", "#F0E442", "#000000"};
const char* colour(int i) { return kPalette[size_t(std::max(i, 0)) % std::size(kPalette)]; }

std::string num(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.1f", v);
    return b;
}

/// A decade label: 1e-3 as "0.001", 1e4 as "10000", beyond as "1e-05".
std::string decade_label(int e) {
    char b[32];
    if (e >= -3 && e <= 4)
        std::snprintf(b, sizeof b, "%g", std::pow(10.0, e));
    else
        std::snprintf(b, sizeof b, "1e%d", e);
    return b;
}

/// The decades [lo, hi] that hold the positive values v (at least one decade).
std::pair<int, int> decades(double vmin, double vmax) {
    int lo = int(std::floor(std::log10(vmin))), hi = int(std::ceil(std::log10(vmax)));
    if (hi <= lo) hi = lo + 1;
    return {lo, hi};
}

std::string header(int w, int h, const std::string& title) {
    std::ostringstream s;
    s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w << "\" height=\"" << h
      << "\" viewBox=\"0 0 " << w << " " << h << "\" font-family=\"sans-serif\" font-size=\"12\">\n"
      << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
      << "<text x=\"" << w / 2 << "\" y=\"20\" text-anchor=\"middle\" font-size=\"14\">"
      << xml_escape(title) << "</text>\n";
    return s.str();
}

}  // namespace

std::string xml_escape(const std::string& text) {
    std::string out;
    for (char c : text) {
        switch (c) {
            case '&':
                out += "&amp;";
                break;
            case '<':
                out += "&lt;";
                break;
            case '>':
                out += "&gt;";
                break;
            case '"':
                out += "&quot;";
                break;
            default:
                out += c;
        }
    }
    return out;
}

std::string svg_loglog(const std::string& title, const std::string& x_label,
                       const std::string& y_label, const std::vector<SvgSeries>& series) {
    double xmin = 1e300, xmax = 0, ymin = 1e300, ymax = 0;
    for (const auto& s : series)
        for (auto [x, y] : s.points)
            if (x > 0 && y > 0 && std::isfinite(x) && std::isfinite(y)) {
                xmin = std::min(xmin, x), xmax = std::max(xmax, x);
                ymin = std::min(ymin, y), ymax = std::max(ymax, y);
            }
    if (xmax <= 0) xmin = 1, xmax = 10, ymin = 1, ymax = 10;  // nothing to draw: empty axes
    // Plain variables, not structured bindings: lambdas below capture them (clang 14).
    const std::pair<int, int> xd = decades(xmin, xmax), yd = decades(ymin, ymax);
    const int xl = xd.first, xh = xd.second, yl = yd.first, yh = yd.second;
    const int w = 760, h = 500, left = 70, right = 200, top = 36, bottom = 52;
    const double pw = w - left - right, ph = h - top - bottom;
    auto px = [&](double x) { return left + (std::log10(x) - xl) / (xh - xl) * pw; };
    auto py = [&](double y) { return top + (yh - std::log10(y)) / (yh - yl) * ph; };
    std::ostringstream s;
    s << header(w, h, title);
    // Grid: decades solid, 2..9 within a decade faint; labels at decades.
    for (int e = xl; e <= xh; ++e) {
        for (int m = 1; m <= (e < xh ? 9 : 1); ++m) {
            double x = px(m * std::pow(10.0, e));
            s << "<line x1=\"" << num(x) << "\" y1=\"" << top << "\" x2=\"" << num(x) << "\" y2=\""
              << top + ph << "\" stroke=\"" << (m == 1 ? "#bbb" : "#eee") << "\"/>\n";
        }
        s << "<text x=\"" << num(px(std::pow(10.0, e))) << "\" y=\"" << top + ph + 16
          << "\" text-anchor=\"middle\">" << decade_label(e) << "</text>\n";
    }
    for (int e = yl; e <= yh; ++e) {
        for (int m = 1; m <= (e < yh ? 9 : 1); ++m) {
            double y = py(m * std::pow(10.0, e));
            s << "<line x1=\"" << left << "\" y1=\"" << num(y) << "\" x2=\"" << left + pw
              << "\" y2=\"" << num(y) << "\" stroke=\"" << (m == 1 ? "#bbb" : "#eee") << "\"/>\n";
        }
        s << "<text x=\"" << left - 6 << "\" y=\"" << num(py(std::pow(10.0, e)) + 4)
          << "\" text-anchor=\"end\">" << decade_label(e) << "</text>\n";
    }
    s << "<rect x=\"" << left << "\" y=\"" << top << "\" width=\"" << pw << "\" height=\"" << ph
      << "\" fill=\"none\" stroke=\"#333\"/>\n"
      << "<text x=\"" << left + pw / 2 << "\" y=\"" << h - 12 << "\" text-anchor=\"middle\">"
      << xml_escape(x_label) << "</text>\n"
      << "<text transform=\"translate(16 " << top + ph / 2
      << ") rotate(-90)\" text-anchor=\"middle\">" << xml_escape(y_label) << "</text>\n";
    int legend_row = 0;
    for (const auto& sr : series) {
        std::ostringstream pts;
        int n = 0;
        for (auto [x, y] : sr.points)
            if (x > 0 && y > 0 && std::isfinite(x) && std::isfinite(y)) {
                pts << (n ? " " : "") << num(px(x)) << "," << num(py(y));
                ++n;
            }
        if (n == 0) continue;
        s << "<polyline fill=\"none\" stroke=\"" << colour(sr.colour) << "\" stroke-width=\""
          << (sr.dashed ? "1" : "2") << "\"" << (sr.dashed ? " stroke-dasharray=\"5 4\"" : "")
          << " points=\"" << pts.str() << "\"/>\n";
        if (!sr.dashed)
            for (auto [x, y] : sr.points)
                if (x > 0 && y > 0 && std::isfinite(x) && std::isfinite(y))
                    s << "<circle cx=\"" << num(px(x)) << "\" cy=\"" << num(py(y))
                      << "\" r=\"2.5\" fill=\"" << colour(sr.colour) << "\"/>\n";
        if (!sr.dashed) {
            double ly = top + 10 + 18 * legend_row++;
            s << "<line x1=\"" << left + pw + 12 << "\" y1=\"" << num(ly) << "\" x2=\""
              << left + pw + 36 << "\" y2=\"" << num(ly) << "\" stroke=\"" << colour(sr.colour)
              << "\" stroke-width=\"2\"/>\n<text x=\"" << left + pw + 42 << "\" y=\"" << num(ly + 4)
              << "\">" << xml_escape(sr.label) << "</text>\n";
        }
    }
    s << "</svg>\n";
    return s.str();
}

std::string svg_log_bars(const std::string& title, const std::string& x_label,
                         const std::vector<std::pair<std::string, double>>& bars) {
    double vmin = 1e300, vmax = 0;
    for (const auto& [label, v] : bars)
        if (v > 0 && std::isfinite(v)) vmin = std::min(vmin, v), vmax = std::max(vmax, v);
    if (vmax <= 0) vmin = 1, vmax = 10;
    const std::pair<int, int> d = decades(vmin, vmax);
    const int lo = d.first - 1, hi = d.second;  // one decade below: the shortest bar keeps length
    const int row = 26, left = 190, right = 90, top = 36, bottom = 48;
    const int w = 760, h = top + bottom + row * int(std::max<size_t>(bars.size(), 1));
    const double pw = w - left - right;
    auto px = [&](double v) { return left + (std::log10(v) - lo) / (hi - lo) * pw; };
    std::ostringstream s;
    s << header(w, h, title);
    for (int e = lo; e <= hi; ++e) {
        double x = px(std::pow(10.0, e));
        s << "<line x1=\"" << num(x) << "\" y1=\"" << top << "\" x2=\"" << num(x) << "\" y2=\""
          << h - bottom << "\" stroke=\"#ccc\"/>\n<text x=\"" << num(x) << "\" y=\""
          << h - bottom + 16 << "\" text-anchor=\"middle\">" << decade_label(e) << "</text>\n";
    }
    for (size_t i = 0; i < bars.size(); ++i) {
        const auto& [label, v] = bars[i];
        const double y = top + row * double(i);
        s << "<text x=\"" << left - 8 << "\" y=\"" << num(y + row / 2.0 + 4)
          << "\" text-anchor=\"end\">" << xml_escape(label) << "</text>\n";
        if (!(v > 0 && std::isfinite(v))) continue;
        char value[32];
        std::snprintf(value, sizeof value, "%.3g", v);
        s << "<rect x=\"" << left << "\" y=\"" << num(y + 4) << "\" width=\"" << num(px(v) - left)
          << "\" height=\"" << row - 8 << "\" fill=\"" << colour(int(i)) << "\"/>\n<text x=\""
          << num(px(v) + 6) << "\" y=\"" << num(y + row / 2.0 + 4) << "\">" << value << "</text>\n";
    }
    s << "<text x=\"" << left + pw / 2 << "\" y=\"" << h - 12 << "\" text-anchor=\"middle\">"
      << xml_escape(x_label) << "</text>\n</svg>\n";
    return s.str();
}

}  // namespace ntraycer
