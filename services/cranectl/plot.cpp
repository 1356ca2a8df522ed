#include "plot.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <random>
#include <sstream>
#include <thread>
#include <utility>
#include <variant>
#include <vector>

#include "crane/util/text.h"

extern char** environ;

namespace cranectl::plot {
namespace {

namespace fs = std::filesystem;

enum class Format { kPng, kSvg };

constexpr int kWidth_px = 1000;
constexpr int kPanelHeight_px = 250;
constexpr int kTitleHeight_px = 40;
constexpr int kDataDigits = 10;  // significant digits of a data point in the script

/// A file that is closed and removed when this goes out of scope, unless released.
class TempFile {
 public:
  TempFile() = default;
  TempFile(std::string path, int fd) : path_(std::move(path)), fd_(fd) {}
  TempFile(TempFile&& other) noexcept
      : path_(std::exchange(other.path_, {})), fd_(std::exchange(other.fd_, -1)) {}
  TempFile& operator=(TempFile&& other) noexcept {
    std::swap(path_, other.path_);
    std::swap(fd_, other.fd_);
    return *this;
  }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  ~TempFile() {
    if (fd_ >= 0) ::close(fd_);
    if (!path_.empty()) ::unlink(path_.c_str());
  }
  const std::string& path() const { return path_; }
  int fd() const { return fd_; }
  /// Keeps the file on disk (it has been renamed away).
  void release() { path_.clear(); }

 private:
  std::string path_;
  int fd_ = -1;
};

std::variant<Format, std::string> format_of(const std::string& path);
std::optional<std::string> check(const Figure& figure);
std::optional<std::string> check(const FloorFigure& figure);
std::string script(const Figure& figure, Format format);
std::string floor_script(const FloorFigure& figure, Format format);
std::optional<std::string> draw(const std::string& script_text, const std::string& path,
                                const std::string& gnuplot);
std::variant<TempFile, std::string> make_temp(const std::string& what);
std::variant<TempFile, std::string> make_output_temp(const fs::path& destination);
std::optional<std::string> write_all(const TempFile& file, const std::string& text);
std::optional<std::string> run_gnuplot(const std::string& gnuplot, const std::string& script_path,
                                       const std::string& output_path, const TempFile& stderr_file);
std::string errno_text(int error) { return std::strerror(error); }

}  // namespace

std::optional<std::string> render(const Figure& figure, const std::string& path) {
  return render(figure, path, "gnuplot");
}

std::optional<std::string> render(const Figure& figure, const std::string& path, const std::string& gnuplot) {
  auto format = format_of(path);
  if (auto* problem = std::get_if<std::string>(&format)) return *problem;
  if (auto problem = check(figure)) return problem;
  return draw(script(figure, std::get<Format>(format)), path, gnuplot);
}

std::optional<std::string> render(const FloorFigure& figure, const std::string& path) {
  return render(figure, path, "gnuplot");
}

std::optional<std::string> render(const FloorFigure& figure, const std::string& path,
                                  const std::string& gnuplot) {
  auto format = format_of(path);
  if (auto* problem = std::get_if<std::string>(&format)) return *problem;
  if (auto problem = check(figure)) return problem;
  return draw(floor_script(figure, std::get<Format>(format)), path, gnuplot);
}

namespace {

/// Runs gnuplot on `script_text` into a temporary file next to `path`, renamed onto it on success.
std::optional<std::string> draw(const std::string& script_text, const std::string& path,
                                const std::string& gnuplot) {
  auto script_file = make_temp("gnuplot script");
  if (auto* problem = std::get_if<std::string>(&script_file)) return *problem;
  auto stderr_file = make_temp("gnuplot stderr");
  if (auto* problem = std::get_if<std::string>(&stderr_file)) return *problem;
  auto output_file = make_output_temp(fs::path(path));
  if (auto* problem = std::get_if<std::string>(&output_file)) return *problem;
  TempFile& script_tmp = std::get<TempFile>(script_file);
  TempFile& output_tmp = std::get<TempFile>(output_file);

  if (auto problem = write_all(script_tmp, script_text)) return problem;
  if (auto problem =
          run_gnuplot(gnuplot, script_tmp.path(), output_tmp.path(), std::get<TempFile>(stderr_file))) {
    return problem;
  }

  std::error_code ec;
  const auto size = fs::file_size(output_tmp.path(), ec);
  if (ec || size == 0) return "gnuplot exited normally but wrote no figure for " + path;
  if (::rename(output_tmp.path().c_str(), path.c_str()) != 0) {
    return "cannot write the figure to " + path + ": " + errno_text(errno);
  }
  output_tmp.release();
  return std::nullopt;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

/// Text from the caller, made fit for a one-line message or a gnuplot string: valid UTF-8 with no
/// control character (a newline would end the script line).
std::string clean(const std::string& s) {
  constexpr std::size_t kMaxBytes = 1000;
  return crane::text::is_clean_text(s, kMaxBytes) ? s : crane::text::printable(s, kMaxBytes);
}

/// A single-quoted gnuplot string: inside one, only a single quote is special, written twice.
std::string quoted(const std::string& s) {
  std::string out = "'";
  for (char c : clean(s)) {
    out += c;
    if (c == '\'') out += '\'';
  }
  return out + "'";
}

std::variant<Format, std::string> format_of(const std::string& path) {
  const std::string extension = fs::path(path).extension().string();
  if (extension.empty()) return "plot file " + clean(path) + " has no extension: use .png or .svg";
  const std::string ext = lower(extension);
  if (ext == ".png") return Format::kPng;
  if (ext == ".svg") return Format::kSvg;
  return "unknown plot file extension '" + clean(extension) + "' in " + clean(path) + ": use .png or .svg";
}

std::string series_name(std::size_t panel_index, const Panel& panel, std::size_t series_index,
                        const Series& series) {
  std::string name = "panel " + std::to_string(panel_index + 1);
  if (!panel.y_label.empty()) name += " ('" + clean(panel.y_label) + "')";
  name += ", series " + std::to_string(series_index + 1);
  if (!series.title.empty()) name += " ('" + clean(series.title) + "')";
  return name;
}

std::optional<std::string> check(const Figure& figure) {
  if (figure.panels.empty()) return "the figure has no panels";
  for (std::size_t p = 0; p < figure.panels.size(); ++p) {
    const Panel& panel = figure.panels[p];
    if (panel.series.empty()) {
      return "panel " + std::to_string(p + 1) + " ('" + clean(panel.y_label) + "') has no series";
    }
    for (std::size_t s = 0; s < panel.series.size(); ++s) {
      const Series& series = panel.series[s];
      const std::string name = series_name(p, panel, s, series);
      if (series.time_s.size() != series.value.size()) {
        return name + ": " + std::to_string(series.time_s.size()) + " time points but " +
               std::to_string(series.value.size()) + " values";
      }
      if (series.time_s.empty()) return name + " has no points";
      for (std::size_t i = 0; i < series.time_s.size(); ++i) {
        if (!std::isfinite(series.time_s[i])) {
          return name + ": time at index " + std::to_string(i) + " is " +
                 crane::text::number(series.time_s[i]);
        }
        if (!std::isfinite(series.value[i])) {
          return name + ": value at index " + std::to_string(i) + " is " +
                 crane::text::number(series.value[i]);
        }
      }
    }
  }
  return std::nullopt;
}

/// Indices of at most kMaxPointsPerSeries points spread evenly over [0, n), first and last kept.
std::vector<std::size_t> kept_points(std::size_t n) {
  std::vector<std::size_t> kept;
  if (n <= kMaxPointsPerSeries) {
    kept.resize(n);
    for (std::size_t i = 0; i < n; ++i) kept[i] = i;
    return kept;
  }
  const std::size_t k = kMaxPointsPerSeries;
  kept.resize(k);
  for (std::size_t i = 0; i < k; ++i) kept[i] = i * (n - 1) / (k - 1);
  return kept;
}

std::string block_name(std::size_t panel, std::size_t series) {
  return "$p" + std::to_string(panel) + "s" + std::to_string(series);
}

/// The script's terminal for `format` at `size` ("W,H" pixels); the output file is the script's
/// first argument (gnuplot -c): no path in the script, no quoting.
void terminal(std::ostream& gp, Format format, const std::string& size) {
  if (format == Format::kPng) {
    gp << "set terminal pngcairo size " << size << " noenhanced font 'sans,10' background rgb 'white'\n";
  } else {
    gp << "set terminal svg size " << size << " dynamic noenhanced font 'sans,10' background rgb 'white'\n";
  }
  gp << "set output ARG1\n";
}

/// The data blocks of panel `p`'s series, and their time range folded into [t_min, t_max].
void series_blocks(std::ostream& gp, std::size_t p, const Panel& panel, double& t_min, double& t_max) {
  for (std::size_t s = 0; s < panel.series.size(); ++s) {
    const Series& series = panel.series[s];
    gp << block_name(p, s) << " << EOD\n";
    for (std::size_t i : kept_points(series.time_s.size())) {
      gp << crane::text::number(series.time_s[i], kDataDigits) << ' '
         << crane::text::number(series.value[i], kDataDigits) << '\n';
    }
    gp << "EOD\n";
    const auto [lo, hi] = std::minmax_element(series.time_s.begin(), series.time_s.end());
    t_min = std::min(t_min, *lo);
    t_max = std::max(t_max, *hi);
  }
}

std::string script(const Figure& figure, Format format) {
  const int panels = static_cast<int>(figure.panels.size());
  const int height_px = kPanelHeight_px * panels + (figure.title.empty() ? 0 : kTitleHeight_px);
  const std::string size = std::to_string(kWidth_px) + "," + std::to_string(height_px);
  std::ostringstream gp;
  terminal(gp, format, size);

  double t_min = INFINITY, t_max = -INFINITY;
  for (std::size_t p = 0; p < figure.panels.size(); ++p) series_blocks(gp, p, figure.panels[p], t_min, t_max);
  if (t_min == t_max) {
    t_min -= 0.5;
    t_max += 0.5;
  }

  gp << "set multiplot layout " << panels << ",1";
  if (!figure.title.empty()) gp << " title " << quoted(figure.title);
  gp << "\n";
  gp << "set xrange [" << crane::text::number(t_min, kDataDigits) << ":"
     << crane::text::number(t_max, kDataDigits) << "]\n";
  gp << "set grid\nset key top right opaque box\nset lmargin 12\nset rmargin 3\n";
  for (std::size_t p = 0; p < figure.panels.size(); ++p) {
    const Panel& panel = figure.panels[p];
    gp << "set ylabel " << quoted(panel.y_label) << "\n";
    if (p + 1 == figure.panels.size()) {
      gp << "set xlabel 'time [s]'\n";
    } else {
      gp << "unset xlabel\n";
    }
    gp << "plot ";
    for (std::size_t s = 0; s < panel.series.size(); ++s) {
      const Series& series = panel.series[s];
      if (s > 0) gp << ", \\\n     ";
      gp << block_name(p, s) << " using 1:2 with lines lw 1.5 dt " << (series.dashed ? 2 : 1) << ' ';
      if (series.title.empty()) {
        gp << "notitle";
      } else {
        gp << "title " << quoted(series.title);
      }
    }
    gp << "\n";
  }
  gp << "unset multiplot\nunset output\n";
  return gp.str();
}

std::optional<std::string> check(const FloorFigure& figure) {
  const auto finite = [](std::initializer_list<double> values) {
    return std::all_of(values.begin(), values.end(), [](double v) { return std::isfinite(v); });
  };
  const auto check_box = [&](const Box& box, const std::string& name) -> std::optional<std::string> {
    if (!finite({box.x_min_m, box.x_max_m, box.y_min_m, box.y_max_m}))
      return name + " has a non-finite corner";
    if (box.x_min_m > box.x_max_m || box.y_min_m > box.y_max_m) return name + " has min > max";
    return std::nullopt;
  };
  if (auto problem = check_box(figure.plan.reach, "the floor plan's reach")) return problem;
  for (const Box& region : figure.plan.regions) {
    if (auto problem = check_box(region, "region '" + clean(region.label) + "'")) return problem;
  }
  for (const Mark& mark : figure.plan.marks) {
    if (!finite({mark.x_m, mark.y_m})) return "point '" + clean(mark.label) + "' is not finite";
  }
  for (std::size_t i = 0; i < figure.plan.paths.size(); ++i) {
    const Path& path = figure.plan.paths[i];
    const std::string name = "floor plan, path " + std::to_string(i + 1) +
                             (path.title.empty() ? std::string() : " ('" + clean(path.title) + "')");
    if (path.x_m.size() != path.y_m.size()) {
      return name + ": " + std::to_string(path.x_m.size()) + " x values but " +
             std::to_string(path.y_m.size()) + " y values";
    }
    if (path.x_m.empty()) return name + " has no points";
    for (std::size_t k = 0; k < path.x_m.size(); ++k) {
      if (!finite({path.x_m[k], path.y_m[k]}))
        return name + ": point " + std::to_string(k) + " is not finite";
    }
  }
  return check(Figure{"", {figure.time_panel}});
}

/// The data block of line `index` of the floor plan.
std::string path_block(std::size_t index) { return "$fp" + std::to_string(index); }

std::string floor_script(const FloorFigure& figure, Format format) {
  // The floor plan on top, kFloorHeight_px tall, its scales equal; the time panel below.
  constexpr int kFloorHeight_px = 600;
  const int title_px = figure.title.empty() ? 0 : kTitleHeight_px;
  const int height_px = kFloorHeight_px + kPanelHeight_px + title_px;
  const std::string size = std::to_string(kWidth_px) + "," + std::to_string(height_px);
  const auto num = [](double v) { return crane::text::number(v, kDataDigits); };
  std::ostringstream gp;
  terminal(gp, format, size);
  const FloorPlan& plan = figure.plan;
  for (std::size_t i = 0; i < plan.paths.size(); ++i) {
    const Path& path = plan.paths[i];
    gp << path_block(i) << " << EOD\n";
    for (std::size_t k : kept_points(path.x_m.size()))
      gp << num(path.x_m[k]) << ' ' << num(path.y_m[k]) << '\n';
    gp << "EOD\n";
  }
  const Panel& panel = figure.time_panel;
  double t_min = INFINITY, t_max = -INFINITY;
  series_blocks(gp, 0, panel, t_min, t_max);
  if (t_min == t_max) {
    t_min -= 0.5;
    t_max += 0.5;
  }

  // The plan's range: the reach, the regions, the points and the paths, with a margin.
  double x_lo = plan.reach.x_min_m, x_hi = plan.reach.x_max_m, y_lo = plan.reach.y_min_m,
         y_hi = plan.reach.y_max_m;
  const auto extend = [&](double x, double y) {
    x_lo = std::min(x_lo, x), x_hi = std::max(x_hi, x), y_lo = std::min(y_lo, y), y_hi = std::max(y_hi, y);
  };
  for (const Box& r : plan.regions) extend(r.x_min_m, r.y_min_m), extend(r.x_max_m, r.y_max_m);
  for (const Mark& m : plan.marks) extend(m.x_m, m.y_m);
  for (const Path& p : plan.paths) {
    for (std::size_t k = 0; k < p.x_m.size(); ++k) extend(p.x_m[k], p.y_m[k]);
  }
  const double margin = 0.05 * std::max({x_hi - x_lo, y_hi - y_lo, 1e-3});

  const double time_share = static_cast<double>(kPanelHeight_px) / height_px;
  const double floor_share = static_cast<double>(kFloorHeight_px) / height_px;
  gp << "set multiplot";
  if (!figure.title.empty()) gp << " title " << quoted(figure.title);
  gp << "\n";
  gp << "set grid\nset key outside right top opaque box\n";
  // The floor plan.
  gp << "set size ratio -1 1," << num(floor_share) << "\nset origin 0," << num(time_share) << "\n";
  gp << "set xrange [" << num(x_lo - margin) << ":" << num(x_hi + margin) << "]\n";
  gp << "set yrange [" << num(y_lo - margin) << ":" << num(y_hi + margin) << "]\n";
  gp << "set xlabel " << quoted(plan.x_label) << "\nset ylabel " << quoted(plan.y_label) << "\n";
  int object = 1;
  gp << "set object " << object++ << " rect from " << num(plan.reach.x_min_m) << ","
     << num(plan.reach.y_min_m) << " to " << num(plan.reach.x_max_m) << "," << num(plan.reach.y_max_m)
     << " fs empty border lc rgb 'black' lw 2 back\n";
  int label = 1;
  for (const Box& r : plan.regions) {
    gp << "set object " << object++ << " rect from " << num(r.x_min_m) << "," << num(r.y_min_m) << " to "
       << num(r.x_max_m) << "," << num(r.y_max_m)
       << " fc rgb '#d95f02' fs transparent solid 0.35 border lc rgb '#d95f02' back\n";
    if (!r.label.empty()) {
      // At the top of its box, inside it, clear of the locations' labels (beside their points).
      gp << "set label " << label++ << " " << quoted(r.label) << " at " << num((r.x_min_m + r.x_max_m) / 2.0)
         << "," << num(r.y_max_m) << " center offset 0,-1 front\n";
    }
  }
  for (const Mark& m : plan.marks) {
    gp << "set label " << label++ << " " << quoted(m.label) << " at " << num(m.x_m) << "," << num(m.y_m)
       << " left offset 0.8,0.8 point pt 7 ps 1.2 lc rgb '#1b9e77' front\n";
  }
  gp << "plot ";
  if (plan.paths.empty()) gp << "NaN notitle";
  for (std::size_t i = 0; i < plan.paths.size(); ++i) {
    const Path& path = plan.paths[i];
    if (i > 0) gp << ", \\\n     ";
    gp << path_block(i) << " using 1:2 with lines lw 2 dt " << (path.dashed ? 2 : 1) << ' ';
    gp << (path.title.empty() ? std::string("notitle") : "title " + quoted(path.title));
  }
  gp << "\nunset object\nunset label\n";
  // The time panel.
  gp << "set size noratio 1," << num(time_share) << "\nset origin 0,0\n";
  gp << "set key outside right top opaque box\n";
  gp << "set xrange [" << num(t_min) << ":" << num(t_max) << "]\nset autoscale y\n";
  gp << "set xlabel 'time [s]'\nset ylabel " << quoted(panel.y_label) << "\n";
  gp << "plot ";
  for (std::size_t s = 0; s < panel.series.size(); ++s) {
    const Series& series = panel.series[s];
    if (s > 0) gp << ", \\\n     ";
    gp << block_name(0, s) << " using 1:2 with lines lw 1.5 dt " << (series.dashed ? 2 : 1) << ' ';
    gp << (series.title.empty() ? std::string("notitle") : "title " + quoted(series.title));
  }
  gp << "\nunset multiplot\nunset output\n";
  return gp.str();
}

std::variant<TempFile, std::string> make_temp(const std::string& what) {
  std::error_code ec;
  const fs::path dir = fs::temp_directory_path(ec);
  if (ec) return "cannot find a temporary directory for the " + what + ": " + ec.message();
  std::string name = (dir / "cranectl-plot-XXXXXX").string();
  const int fd = ::mkostemp(name.data(), O_CLOEXEC);
  if (fd < 0)
    return "cannot create a temporary file for the " + what + " in " + dir.string() + ": " +
           errno_text(errno);
  return TempFile(std::move(name), fd);
}

/// A new empty file next to `destination`, so that the finished figure can be renamed onto it.
/// Created with mode 0666 less the umask, as the figure file itself would be.
std::variant<TempFile, std::string> make_output_temp(const fs::path& destination) {
  const fs::path dir = destination.has_parent_path() ? destination.parent_path() : fs::path(".");
  std::random_device random;
  int error = 0;
  for (int attempt = 0; attempt < 16; ++attempt) {
    std::ostringstream name;
    name << '.' << destination.filename().string() << '.' << ::getpid() << '.' << std::hex << random()
         << ".tmp";
    std::string path = (dir / name.str()).string();
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0) return TempFile(std::move(path), fd);
    error = errno;
    if (error != EEXIST) break;
  }
  return "cannot create the figure file in " + clean(dir.string()) + ": " + errno_text(error);
}

std::optional<std::string> write_all(const TempFile& file, const std::string& text) {
  std::size_t written = 0;
  while (written < text.size()) {
    const ssize_t n = ::write(file.fd(), text.data() + written, text.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return "cannot write the gnuplot script " + file.path() + ": " + errno_text(errno);
    written += static_cast<std::size_t>(n);
  }
  return std::nullopt;
}

/// The last non-empty line gnuplot wrote to stderr (its error message), or a note that there is none.
std::string last_line(const std::string& path) {
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line)) {
    const auto end = line.find_last_not_of(" \t\r");
    if (end != std::string::npos) last = line.substr(0, end + 1);
  }
  const auto begin = last.find_first_not_of(" \t");
  if (begin == std::string::npos) return "(nothing on stderr)";
  return crane::text::printable(last.substr(begin));
}

std::string not_found(const std::string& gnuplot) {
  const std::string where = gnuplot.find('/') == std::string::npos ? gnuplot + " not found on PATH"
                                                                   : "gnuplot not found at " + clean(gnuplot);
  return where + ": install the Debian package gnuplot-nox";
}

/// Runs `gnuplot -d -c script output` (no shell, no startup file) with stdin and stdout on
/// /dev/null and stderr into `stderr_file`; waits at most kGnuplotTimeout_s, then kills it.
std::optional<std::string> run_gnuplot(const std::string& gnuplot, const std::string& script_path,
                                       const std::string& output_path, const TempFile& stderr_file) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, stderr_file.fd(), STDERR_FILENO);

  std::vector<std::string> args = {gnuplot, "-d", "-c", script_path, output_path};
  std::vector<char*> argv;
  for (auto& arg : args) argv.push_back(arg.data());
  argv.push_back(nullptr);

  pid_t pid = 0;
  const int spawn_error = ::posix_spawnp(&pid, gnuplot.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawn_error == ENOENT || spawn_error == ENOTDIR) return not_found(gnuplot);
  if (spawn_error != 0) return "cannot run " + clean(gnuplot) + ": " + errno_text(spawn_error);

  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + std::chrono::duration<double>(kGnuplotTimeout_s);
  auto pause = std::chrono::milliseconds(1);
  int status = 0;
  for (;;) {
    const pid_t done = ::waitpid(pid, &status, WNOHANG);
    if (done == pid) break;
    if (done < 0 && errno != EINTR) return "cannot wait for gnuplot: " + errno_text(errno);
    if (Clock::now() >= deadline) {
      ::kill(pid, SIGKILL);
      while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
      }
      return "gnuplot did not finish within " + crane::text::number(kGnuplotTimeout_s) + " s and was killed";
    }
    std::this_thread::sleep_for(pause);
    pause = std::min(pause * 2, std::chrono::milliseconds(20));
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return std::nullopt;
  if (WIFEXITED(status)) {
    return "gnuplot exited with status " + std::to_string(WEXITSTATUS(status)) + ": " +
           last_line(stderr_file.path());
  }
  return "gnuplot was killed by signal " + std::to_string(WTERMSIG(status)) + ": " +
         last_line(stderr_file.path());
}

}  // namespace
}  // namespace cranectl::plot
