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

}  // namespace cranectl::plot
