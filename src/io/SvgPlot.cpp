#include "io/SvgPlot.h"

#include "core/Error.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

namespace handvdb {

namespace {

std::string escape(const std::string& s) {
    std::string out;
    for (char c : s) {
        if (c == '&')
            out += "&amp;";
        else if (c == '<')
            out += "&lt;";
        else if (c == '>')
            out += "&gt;";
        else if (c == '"')
            out += "&quot;";
        else
            out += c;
    }
    return out;
}

std::string number(double v) {
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%g", v);
    return buf;
}

std::string coord(double v) {
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%.2f", v);
    return buf;
}

/// 1-2-5 ticks (or decades when there are too many) covering [lo, hi], lo > 0.
std::vector<double> logTicks(double lo, double hi) {
    std::vector<double> ticks;
    const std::array<std::array<double, 3>, 2> stepSets = {{{1, 2, 5}, {1, 0, 0}}};
    for (const auto& steps : stepSets) {
        ticks.clear();
        for (int e = int(std::floor(std::log10(lo))) - 1; e <= int(std::ceil(std::log10(hi))); ++e)
            for (int k = 0; k < 3; ++k) {
                if (steps[k] == 0) continue;
                const double t = steps[k] * std::pow(10.0, e);
                if (t >= lo * (1 - 1e-9) && t <= hi * (1 + 1e-9)) ticks.push_back(t);
            }
        if (ticks.size() <= 8) break;
    }
    return ticks;
}

struct Range {
    double lo = std::numeric_limits<double>::infinity(), hi = 0;
    void add(double v) {
        if (v > 0 && std::isfinite(v)) {
            lo = std::min(lo, v);
            hi = std::max(hi, v);
        }
    }
    bool empty() const { return !(hi > 0); }
    /// Padded outward to whole 1-2-5 values so that the data never touches the frame.
    void pad() {
        if (empty()) {
            lo = 1;
            hi = 10;
            return;
        }
        if (hi / lo < 1.5) {
            lo /= 1.5;
            hi *= 1.5;
        }
        const double margin = std::pow(hi / lo, 0.05);
        lo /= margin;
        hi *= margin;
    }
};

void panelSvg(std::ostringstream& svg, const PlotPanel& panel, double x0, double y0, double w,
              double h) {
    Range xr, yr;
    for (const PlotSeries& s : panel.series) {
        if (s.x.size() != s.y.size())
            throw Error("plot: series '" + s.label + "' has " + std::to_string(s.x.size()) +
                        " x values and " + std::to_string(s.y.size()) + " y values");
        for (size_t i = 0; i < s.x.size(); ++i)
            if (s.x[i] > 0 && s.y[i] > 0) {
                xr.add(s.x[i]);
                yr.add(s.y[i]);
            }
    }
    for (double t : panel.xTicks)
        xr.add(t);
    xr.pad();
    yr.pad();
    const double left = x0 + 70, right = x0 + w - 15, top = y0 + 30, bottom = y0 + h - 50;
    auto X = [&](double v) {
        return left + (std::log(v) - std::log(xr.lo)) / (std::log(xr.hi) - std::log(xr.lo)) *
                          (right - left);
    };
    auto Y = [&](double v) {
        return bottom - (std::log(v) - std::log(yr.lo)) / (std::log(yr.hi) - std::log(yr.lo)) *
                            (bottom - top);
    };
    svg << "<text x=\"" << coord((left + right) / 2) << "\" y=\"" << coord(y0 + 18)
        << "\" text-anchor=\"middle\" font-size=\"14\" font-weight=\"bold\">" << escape(panel.title)
        << "</text>\n";
    // Grid and ticks.
    const std::vector<double> xt = panel.xTicks.empty() ? logTicks(xr.lo, xr.hi) : panel.xTicks;
    for (double t : xt) {
        if (!(t > 0)) continue;
        svg << "<line x1=\"" << coord(X(t)) << "\" y1=\"" << coord(top) << "\" x2=\"" << coord(X(t))
            << "\" y2=\"" << coord(bottom) << "\" stroke=\"#ddd\"/>\n";
        svg << "<text x=\"" << coord(X(t)) << "\" y=\"" << coord(bottom + 16)
            << "\" text-anchor=\"middle\" font-size=\"11\">" << number(t) << "</text>\n";
    }
    for (double t : logTicks(yr.lo, yr.hi)) {
        svg << "<line x1=\"" << coord(left) << "\" y1=\"" << coord(Y(t)) << "\" x2=\""
            << coord(right) << "\" y2=\"" << coord(Y(t)) << "\" stroke=\"#ddd\"/>\n";
        svg << "<text x=\"" << coord(left - 5) << "\" y=\"" << coord(Y(t) + 4)
            << "\" text-anchor=\"end\" font-size=\"11\">" << number(t) << "</text>\n";
    }
    svg << "<rect x=\"" << coord(left) << "\" y=\"" << coord(top) << "\" width=\""
        << coord(right - left) << "\" height=\"" << coord(bottom - top)
        << "\" fill=\"none\" stroke=\"#333\"/>\n";
    svg << "<text x=\"" << coord((left + right) / 2) << "\" y=\"" << coord(bottom + 36)
        << "\" text-anchor=\"middle\" font-size=\"12\">" << escape(panel.xLabel) << "</text>\n";
    svg << "<text transform=\"translate(" << coord(x0 + 16) << "," << coord((top + bottom) / 2)
        << ") rotate(-90)\" text-anchor=\"middle\" font-size=\"12\">" << escape(panel.yLabel)
        << "</text>\n";
    // Legend in the inner corner that covers the fewest data points.
    size_t drawn = 0, longest = 0;
    std::vector<std::pair<double, double>> dataPoints;
    for (const PlotSeries& s : panel.series) {
        bool any = false;
        for (size_t i = 0; i < s.x.size(); ++i)
            if (s.x[i] > 0 && s.y[i] > 0 && std::isfinite(s.x[i]) && std::isfinite(s.y[i])) {
                const double px = X(s.x[i]), py = Y(s.y[i]);
                if (any) { // points along the segment from the previous one, so lines count too
                    const auto [qx, qy] = dataPoints.back();
                    for (int k = 1; k < 8; ++k)
                        dataPoints.emplace_back(qx + (px - qx) * k / 8.0, qy + (py - qy) * k / 8.0);
                }
                dataPoints.emplace_back(px, py);
                any = true;
            }
        if (any) {
            ++drawn;
            longest = std::max(longest, s.label.size());
        }
    }
    const double legendW = 45 + 6.2 * double(longest), legendH = 15.0 * double(drawn) + 6;
    double legendX = left, legendY = top;
    size_t bestCovered = SIZE_MAX;
    for (int corner = 0; corner < 4; ++corner) {
        const double lx = (corner & 1) ? right - legendW : left;
        const double ly = (corner & 2) ? bottom - legendH : top;
        size_t covered = 0;
        for (const auto& [px, py] : dataPoints)
            covered +=
                px >= lx - 6 && px <= lx + legendW + 6 && py >= ly - 6 && py <= ly + legendH + 6;
        if (covered < bestCovered) {
            bestCovered = covered;
            legendX = lx;
            legendY = ly;
        }
    }
    svg << "<rect x=\"" << coord(legendX + 2) << "\" y=\"" << coord(legendY + 2) << "\" width=\""
        << coord(legendW - 4) << "\" height=\"" << coord(legendH - 4)
        << "\" fill=\"white\" fill-opacity=\"0.85\" stroke=\"#ccc\"/>\n";
    // Series.
    int legendRow = 0;
    for (const PlotSeries& s : panel.series) {
        std::string points;
        for (size_t i = 0; i < s.x.size(); ++i)
            if (s.x[i] > 0 && s.y[i] > 0 && std::isfinite(s.x[i]) && std::isfinite(s.y[i]))
                points += coord(X(s.x[i])) + "," + coord(Y(s.y[i])) + " ";
        if (points.empty()) continue;
        svg << "<polyline fill=\"none\" stroke=\"" << escape(s.color) << "\" stroke-width=\"2\""
            << (s.dash.empty() ? "" : " stroke-dasharray=\"" + escape(s.dash) + "\"")
            << " points=\"" << points << "\"/>\n";
        if (s.markers)
            for (size_t i = 0; i < s.x.size(); ++i)
                if (s.x[i] > 0 && s.y[i] > 0 && std::isfinite(s.x[i]) && std::isfinite(s.y[i]))
                    svg << "<circle cx=\"" << coord(X(s.x[i])) << "\" cy=\"" << coord(Y(s.y[i]))
                        << "\" r=\"3\" fill=\"" << escape(s.color) << "\"/>\n";
        const double ly = legendY + 16 + 15 * legendRow++;
        svg << "<line x1=\"" << coord(legendX + 8) << "\" y1=\"" << coord(ly - 4) << "\" x2=\""
            << coord(legendX + 30) << "\" y2=\"" << coord(ly - 4) << "\" stroke=\""
            << escape(s.color) << "\" stroke-width=\"2\""
            << (s.dash.empty() ? "" : " stroke-dasharray=\"" + escape(s.dash) + "\"") << "/>\n";
        svg << "<text x=\"" << coord(legendX + 35) << "\" y=\"" << coord(ly)
            << "\" font-size=\"11\">" << escape(s.label) << "</text>\n";
    }
}

} // namespace

std::string logLogPlotSvg(const std::vector<PlotPanel>& panels, const std::string& title,
                          int panelWidth, int panelHeight) {
    const int n = std::max<int>(1, int(panels.size()));
    const int width = n * panelWidth, height = panelHeight + 30;
    std::ostringstream svg;
    svg << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
        << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
        << "\" viewBox=\"0 0 " << width << " " << height << "\" font-family=\"sans-serif\">\n"
        << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
        << "<text x=\"" << width / 2 << "\" y=\"20\" text-anchor=\"middle\" font-size=\"15\">"
        << escape(title) << "</text>\n";
    for (size_t k = 0; k < panels.size(); ++k)
        panelSvg(svg, panels[k], double(k) * panelWidth, 30, panelWidth, panelHeight);
    svg << "</svg>\n";
    return svg.str();
}

} // namespace handvdb
