#pragma once
/// Small SVG charts for the study's report, written without any plotting tool: a log-log line
/// chart (error against time) and a horizontal bar chart on a log axis (error at equal time).
#include <string>
#include <vector>

namespace ntraycer {

/// One curve of a line chart: points (x, y) with x, y > 0 (others are skipped), drawn solid or
/// dashed, in the colour of its series index.
struct SvgSeries {
    std::string label;
    std::vector<std::pair<double, double>> points;
    int colour = 0;       ///< index into the palette
    bool dashed = false;  ///< dashed curves share a solid curve's colour and have no legend entry
};

/// A log-log chart with decade grid lines, axis labels, a title and a legend.
std::string svg_loglog(const std::string& title, const std::string& x_label,
                       const std::string& y_label, const std::vector<SvgSeries>& series);

/// Horizontal bars of positive values on a log axis, one per label, the value printed beside
/// each bar.
std::string svg_log_bars(const std::string& title, const std::string& x_label,
                         const std::vector<std::pair<std::string, double>>& bars);

/// `text` with &, <, >, " escaped for XML.
std::string xml_escape(const std::string& text);

}  // namespace ntraycer
