// cranectl::plot::render: figures drawn by gnuplot, and the errors it reports instead.
// The rendering tests need gnuplot on PATH (CI installs gnuplot-nox) and skip without it.

#include "plot.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace cranectl::plot {
namespace {

namespace fs = std::filesystem;

bool gnuplot_on_path() {
  const char* path = std::getenv("PATH");
  if (path == nullptr) return false;
  std::stringstream dirs(path);
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    const fs::path candidate = fs::path(dir.empty() ? "." : dir) / "gnuplot";
    if (::access(candidate.c_str(), X_OK) == 0) return true;
  }
  return false;
}

#define SKIP_WITHOUT_GNUPLOT() \
  if (!gnuplot_on_path()) GTEST_SKIP() << "gnuplot is not on PATH (Debian package gnuplot-nox)"

std::string read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

Series sine(std::string title, std::size_t n, double amplitude, bool dashed = false) {
  Series s;
  s.title = std::move(title);
  s.dashed = dashed;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = 10.0 * static_cast<double>(i) / static_cast<double>(n - 1);
    s.time_s.push_back(t);
    s.value.push_back(amplitude * std::sin(t));
  }
  return s;
}

Figure two_panel_figure() {
  Figure figure;
  figure.title = "move 0 m -> 12 m";
  figure.panels.push_back(
      Panel{"trolley [m]", {sine("trolley position", 200, 12.0), sine("plan", 200, 11.0, true)}});
  figure.panels.push_back(Panel{"swing [deg]", {sine("swing angle", 200, 3.0)}});
  return figure;
}

class PlotTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string name = (fs::temp_directory_path() / "crane-plot-test-XXXXXX").string();
    ASSERT_NE(::mkdtemp(name.data()), nullptr);
    dir_ = name;
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  /// An executable shell script in the test directory, standing in for gnuplot.
  std::string fake_gnuplot(const std::string& body) {
    const fs::path path = dir_ / "fake-gnuplot";
    std::ofstream(path) << "#!/bin/sh\n" << body << "\n";
    fs::permissions(path, fs::perms::owner_all);
    return path.string();
  }
  /// No file besides `keep` is left in the directory (the temporary output file is gone).
  void expect_only(const std::vector<std::string>& keep) {
    for (const auto& entry : fs::directory_iterator(dir_)) {
      const std::string name = entry.path().filename().string();
      EXPECT_NE(std::find(keep.begin(), keep.end(), name), keep.end()) << "left behind: " << name;
    }
  }
  fs::path dir_;
};

TEST_F(PlotTest, SvgHasTheSeriesTitles) {
  SKIP_WITHOUT_GNUPLOT();
  const fs::path out = dir_ / "move.svg";
  ASSERT_EQ(render(two_panel_figure(), out.string()), std::nullopt);
  const std::string svg = read(out);
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  for (const char* text :
       {"trolley position", "plan", "swing angle", "trolley [m]", "swing [deg]", "time [s]"}) {
    EXPECT_NE(svg.find(text), std::string::npos) << text;
  }
  expect_only({"move.svg"});
}

TEST_F(PlotTest, PngBeginsWithThePngSignature) {
  SKIP_WITHOUT_GNUPLOT();
  const fs::path out = dir_ / "move.PNG";  // the extension is case-insensitive
  ASSERT_EQ(render(two_panel_figure(), out.string()), std::nullopt);
  const std::string png = read(out);
  ASSERT_GE(png.size(), 8u);
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  expect_only({"move.PNG"});
}

TEST_F(PlotTest, TitleWithSingleQuoteRenders) {
  SKIP_WITHOUT_GNUPLOT();
  Figure figure;
  figure.title = "crane's 'first' move";
  figure.panels.push_back(Panel{"hoist's cable [m]", {sine("it's the cable", 50, 2.0)}});
  const fs::path out = dir_ / "it's here.svg";  // the path goes to gnuplot as an argument, unquoted
  ASSERT_EQ(render(figure, out.string()), std::nullopt);
  const std::string svg = read(out);
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("the cable"), std::string::npos);
}

TEST_F(PlotTest, LongSeriesAreThinned) {
  SKIP_WITHOUT_GNUPLOT();
  Figure figure;
  figure.panels.push_back(Panel{"swing [deg]", {sine("swing", 200000, 3.0)}});
  const fs::path out = dir_ / "long.svg";
  ASSERT_EQ(render(figure, out.string()), std::nullopt);
  // 200000 points would take several MB of SVG path; 4000 take well under 200 kB.
  EXPECT_LT(fs::file_size(out), 200'000u);
}

TEST_F(PlotTest, UnknownExtensionIsNamed) {
  const auto error = render(two_panel_figure(), (dir_ / "move.pdf").string());
  ASSERT_TRUE(error.has_value());
  EXPECT_NE(error->find("'.pdf'"), std::string::npos) << *error;
  const auto none = render(two_panel_figure(), (dir_ / "move").string());
  ASSERT_TRUE(none.has_value());
  EXPECT_NE(none->find("no extension"), std::string::npos) << *none;
}

TEST_F(PlotTest, MissingGnuplotIsNotFound) {
  const auto error = render(two_panel_figure(), (dir_ / "move.svg").string(), "/nonexistent/gnuplot");
  ASSERT_TRUE(error.has_value());
  EXPECT_NE(error->find("not found"), std::string::npos) << *error;
  EXPECT_NE(error->find("gnuplot-nox"), std::string::npos) << *error;
  expect_only({});
}

TEST_F(PlotTest, GnuplotNotOnPathIsNamed) {
  const char* saved = std::getenv("PATH");
  const std::string old_path = saved ? saved : "";
  ::setenv("PATH", dir_.c_str(), 1);  // an empty directory
  const auto error = render(two_panel_figure(), (dir_ / "move.svg").string());
  ::setenv("PATH", old_path.c_str(), 1);
  EXPECT_EQ(error, "gnuplot not found on PATH: install the Debian package gnuplot-nox");
}

TEST_F(PlotTest, GnuplotFailureGivesStatusAndLastStderrLine) {
  const fs::path out = dir_ / "move.svg";
  std::ofstream(out) << "earlier figure";
  const std::string gnuplot =
      fake_gnuplot("echo 'first line' >&2; echo '\"x.gp\" line 3: no luck' >&2; exit 3");
  const auto error = render(two_panel_figure(), out.string(), gnuplot);
  ASSERT_TRUE(error.has_value());
  EXPECT_NE(error->find("exited with status 3"), std::string::npos) << *error;
  EXPECT_NE(error->find("line 3: no luck"), std::string::npos) << *error;
  EXPECT_EQ(error->find('\n'), std::string::npos) << *error;
  EXPECT_EQ(read(out), "earlier figure");  // a failed render leaves the old file alone
  expect_only({"move.svg", "fake-gnuplot"});
}

TEST_F(PlotTest, NoOutputWrittenIsAnError) {
  const auto error = render(two_panel_figure(), (dir_ / "move.svg").string(), fake_gnuplot("exit 0"));
  ASSERT_TRUE(error.has_value());
  EXPECT_NE(error->find("wrote no figure"), std::string::npos) << *error;
  expect_only({"fake-gnuplot"});
}

TEST_F(PlotTest, MissingDirectoryIsAnError) {
  const auto error =
      render(two_panel_figure(), (dir_ / "no-such-dir" / "move.svg").string(), "/nonexistent/gnuplot");
  ASSERT_TRUE(error.has_value());
  EXPECT_NE(error->find("no-such-dir"), std::string::npos) << *error;
}

TEST_F(PlotTest, MismatchedSeriesSizesAreAnError) {
  Figure figure = two_panel_figure();
  figure.panels[1].series[0].value.pop_back();
  const auto error = render(figure, (dir_ / "move.svg").string(), "/nonexistent/gnuplot");
  ASSERT_TRUE(error.has_value());
  EXPECT_NE(error->find("200 time points but 199 values"), std::string::npos) << *error;
  EXPECT_NE(error->find("swing angle"), std::string::npos) << *error;
}

TEST_F(PlotTest, NonFiniteValuesAreAnError) {
  Figure figure = two_panel_figure();
  figure.panels[0].series[1].value[7] = std::numeric_limits<double>::quiet_NaN();
  auto error = render(figure, (dir_ / "move.svg").string(), "/nonexistent/gnuplot");
  ASSERT_TRUE(error.has_value());
  EXPECT_NE(error->find("value at index 7 is nan"), std::string::npos) << *error;
  EXPECT_NE(error->find("'plan'"), std::string::npos) << *error;

  figure = two_panel_figure();
  figure.panels[0].series[0].time_s[3] = std::numeric_limits<double>::infinity();
  error = render(figure, (dir_ / "move.svg").string(), "/nonexistent/gnuplot");
  ASSERT_TRUE(error.has_value());
  EXPECT_NE(error->find("time at index 3 is inf"), std::string::npos) << *error;
}

TEST_F(PlotTest, EmptyFigurePanelAndSeriesAreErrors) {
  const std::string out = (dir_ / "move.svg").string();
  EXPECT_TRUE(render(Figure{}, out, "/nonexistent/gnuplot").has_value());
  Figure figure;
  figure.panels.push_back(Panel{"swing [deg]", {}});
  auto error = render(figure, out, "/nonexistent/gnuplot");
  ASSERT_TRUE(error.has_value());
  EXPECT_NE(error->find("no series"), std::string::npos) << *error;
  figure.panels[0].series.push_back(Series{"swing", {}, {}});
  error = render(figure, out, "/nonexistent/gnuplot");
  ASSERT_TRUE(error.has_value());
  EXPECT_NE(error->find("no points"), std::string::npos) << *error;
}

/// A route around a tall region of a small hall: two regions, three locations, a planned and a
/// measured load path, and the load's lowest point against the regions' tops.
FloorFigure hall_figure() {
  FloorFigure figure;
  figure.title = "route bay-a -> press-feed";
  figure.plan.reach = {"", 0.0, 1.0, 0.0, 1.5};
  figure.plan.regions = {{"machine (top 0.90 m)", 0.3, 0.7, 0.5, 0.9},
                         {"pallets (top 0.30 m)", 0.6, 0.9, 1.1, 1.4}};
  figure.plan.marks = {{"bay-a", 0.5, 0.2}, {"press-feed", 0.5, 1.3}, {"store", 0.1, 1.0}};
  Path planned{"planned load path", {0.5, 0.8, 0.8, 0.5}, {0.2, 0.45, 0.95, 1.3}, true};
  Path measured{"simulated load path", {0.5, 0.8, 0.8, 0.5}, {0.2, 0.45, 0.95, 1.3}, false};
  figure.plan.paths = {planned, measured};
  figure.time_panel = Panel{"height above floor [m]",
                            {sine("load's lowest point", 100, 0.5), sine("region top", 100, 0.3, true)}};
  return figure;
}

TEST_F(PlotTest, FloorFigureHasRegionsLocationsAndPaths) {
  SKIP_WITHOUT_GNUPLOT();
  const fs::path out = dir_ / "route.svg";
  ASSERT_EQ(render(hall_figure(), out.string()), std::nullopt);
  const std::string svg = read(out);
  for (const char* text : {"machine (top 0.90 m)", "pallets (top 0.30 m)", "bay-a", "press-feed", "store",
                           "planned load path", "simulated load path", "load's lowest point", "time [s]",
                           "trolley x [m]", "bridge y [m]", "height above floor [m]"}) {
    EXPECT_NE(svg.find(text), std::string::npos) << text;
  }
  expect_only({"route.svg"});
  // A floor plan without paths (a plan refused) still draws the floor.
  FloorFigure empty = hall_figure();
  empty.plan.paths.clear();
  const fs::path png = dir_ / "floor.png";
  ASSERT_EQ(render(empty, png.string()), std::nullopt);
  EXPECT_EQ(read(png).substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
}

TEST_F(PlotTest, FloorFigureErrorsAreNamed) {
  const std::string out = (dir_ / "route.svg").string();
  FloorFigure figure = hall_figure();
  figure.plan.regions[1].x_max_m = 0.5;  // below its min
  auto error = render(figure, out, "/nonexistent/gnuplot");
  ASSERT_TRUE(error.has_value());
  EXPECT_NE(error->find("region 'pallets (top 0.30 m)' has min > max"), std::string::npos) << *error;
  figure = hall_figure();
  figure.plan.paths[1].y_m.pop_back();
  error = render(figure, out, "/nonexistent/gnuplot");
  ASSERT_TRUE(error.has_value());
  EXPECT_NE(error->find("('simulated load path'): 4 x values but 3 y values"), std::string::npos) << *error;
  figure = hall_figure();
  figure.plan.marks[0].x_m = std::numeric_limits<double>::quiet_NaN();
  error = render(figure, out, "/nonexistent/gnuplot");
  ASSERT_TRUE(error.has_value());
  EXPECT_NE(error->find("'bay-a' is not finite"), std::string::npos) << *error;
  figure = hall_figure();
  figure.time_panel.series.clear();
  error = render(figure, out, "/nonexistent/gnuplot");
  ASSERT_TRUE(error.has_value());
  EXPECT_NE(error->find("no series"), std::string::npos) << *error;
  EXPECT_NE(render(hall_figure(), (dir_ / "route.pdf").string())->find("'.pdf'"), std::string::npos);
  expect_only({});
}

}  // namespace
}  // namespace cranectl::plot
