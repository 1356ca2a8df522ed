#pragma once
// Time-series figures for cranectl, drawn by gnuplot (Debian package gnuplot-nox).
//
// In:  a Figure — a title and panels stacked vertically over one shared x axis, "time [s]"; each
//      panel has a y label with its unit and one or more series (time in s, value in the panel's
//      unit). Values are plotted as given: convert to the unit a person reads (deg, m) first.
// Out: a .png (pngcairo) or .svg file at `path`, about 1000 px wide and 250 px high per panel, a
//      legend and a grid in every panel. Series longer than kMaxPointsPerSeries points are thinned
//      evenly (first and last point kept) to keep the file small.
// State: none. render() writes the data inline into a temporary gnuplot script, runs gnuplot on
//      it without a shell, waits at most kGnuplotTimeout_s (then kills it) and removes its
//      temporary files. The figure goes to a temporary file next to `path` that is renamed onto
//      `path` only when gnuplot succeeded, so a failed render leaves an earlier file untouched.
//      It blocks: call it off any event loop.
//
// A FloorFigure is a route on the crane's floor: a floor plan (x, y, equal scales) with the
// crane's reach as a frame, the blocked regions as filled boxes and the locations as points, each
// labelled, and the load's paths as lines; below it one time panel (the load's lowest point
// against the regions' tops). The same rules for the file, gnuplot and its errors.

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace cranectl::plot {

/// One line in a panel: value[i] at time_s[i]. Both vectors have the same size, at least one
/// point, all finite.
struct Series {
  std::string title;  ///< legend entry; empty: no legend entry
  std::vector<double> time_s, value;
  bool dashed = false;
};

/// One plot of the figure.
struct Panel {
  std::string y_label;  ///< with its unit, e.g. "swing [deg]"
  std::vector<Series> series;
};

struct Figure {
  std::string title;          ///< above the first panel; may be empty
  std::vector<Panel> panels;  ///< stacked top to bottom, sharing the time axis
};

/// A rectangle of the floor plan [m], labelled at its centre ("" : no label).
struct Box {
  std::string label;
  double x_min_m = 0.0, x_max_m = 0.0, y_min_m = 0.0, y_max_m = 0.0;
};

/// A point of the floor plan [m], labelled beside it.
struct Mark {
  std::string label;
  double x_m = 0.0, y_m = 0.0;
};

/// A line on the floor plan: (x_m[i], y_m[i]) [m], both the same size, at least one point.
struct Path {
  std::string title;  ///< legend entry; empty: none
  std::vector<double> x_m, y_m;
  bool dashed = false;
};

/// The floor seen from above: x along the rail (horizontal), y along the runway.
struct FloorPlan {
  std::string x_label = "trolley x [m]", y_label = "bridge y [m]";
  Box reach;                 ///< the crane's reach (rail × runway), a frame; its label is ignored
  std::vector<Box> regions;  ///< filled, labelled boxes
  std::vector<Mark> marks;   ///< labelled points
  std::vector<Path> paths;   ///< lines, in the legend
};

/// A floor plan above one time panel.
struct FloorFigure {
  std::string title;  ///< above the floor plan; may be empty
  FloorPlan plan;
  Panel time_panel;  ///< below the plan, its x axis "time [s]"; at least one series
};

/// Series longer than this are thinned to this many points.
inline constexpr std::size_t kMaxPointsPerSeries = 4000;
/// How long gnuplot may run before it is killed.
inline constexpr double kGnuplotTimeout_s = 60.0;

/// Renders `figure` to `path` with the `gnuplot` found on PATH. The format comes from the
/// extension: .png (pngcairo) or .svg (svg), case-insensitive; any other is an error.
/// Returns nullopt on success, else a one-line message naming what is wrong: the extension, the
/// panel and series with mismatched sizes, no points or a non-finite number, gnuplot not found
/// ("gnuplot not found on PATH: install the Debian package gnuplot-nox"), gnuplot's exit status
/// with the last line of its stderr, a timeout, or an output file that was not written.
std::optional<std::string> render(const Figure& figure, const std::string& path);

/// Same with an explicit gnuplot executable: a name searched on PATH, or a path (with a '/').
std::optional<std::string> render(const Figure& figure, const std::string& path, const std::string& gnuplot);

/// Renders a floor figure to `path` as render() does a Figure: the same formats, file handling,
/// and errors (a box with min > max or a non-finite coordinate is named).
std::optional<std::string> render(const FloorFigure& figure, const std::string& path);
std::optional<std::string> render(const FloorFigure& figure, const std::string& path,
                                  const std::string& gnuplot);

}  // namespace cranectl::plot
