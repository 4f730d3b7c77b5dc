#pragma once
/// @file SvgPlot.h
/// @brief Log-log line plots as SVG text (panels side by side, each with its axes, decade or
/// 1-2-5 ticks, legend). Write the text with io/AtomicFile.h's writeTextFileAtomically.

#include <string>
#include <vector>

namespace handvdb {

struct PlotSeries {
    std::string label;
    std::vector<double> x, y;      ///< same size; points with x <= 0 or y <= 0 are left out
    std::string color = "#1f4e9c"; ///< any SVG colour
    std::string dash;              ///< SVG stroke-dasharray ("6 4"); empty = solid
    bool markers = true;           ///< a dot at every point
};

struct PlotPanel {
    std::string title, xLabel, yLabel;
    std::vector<PlotSeries> series;
    std::vector<double> xTicks; ///< tick positions on x; empty = 1-2-5 ticks of the data range
};

/// @brief The panels left to right in one SVG document (panelWidth x panelHeight pixels each),
/// both axes logarithmic, with title above. Throws handvdb::Error when a series' x and y sizes
/// differ.
std::string logLogPlotSvg(const std::vector<PlotPanel>& panels, const std::string& title,
                          int panelWidth = 480, int panelHeight = 360);

} // namespace handvdb
