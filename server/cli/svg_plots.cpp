#include "server/cli/svg_plots.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

namespace evb::server {
namespace {

constexpr double kPlotWidth = 480, kHeight = 420;
constexpr double kLeft = 70, kTop = 40, kBottom = 60;  // plot margins; the legend is on the right
const char* const kColours[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728",
                                "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"};

const char* colour(std::size_t i) { return kColours[i % (sizeof(kColours) / sizeof(*kColours))]; }

std::string escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '<')
      out += "&lt;";
    else if (c == '>')
      out += "&gt;";
    else if (c == '&')
      out += "&amp;";
    else
      out += c;
  }
  return out;
}

std::string number(double v) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.1f", v);
  return text;
}

// One SVG document with a plot area [kLeft, kLeft + kPlotWidth] x [kTop, kHeight - kBottom], a
// linear y axis from 0 to y_max, and on the right a legend as wide as the longest group label.
class Canvas {
 public:
  Canvas(const std::string& title, const std::string& y_label, double y_max,
         const std::vector<GroupStatistics>& groups)
      : y_max_(y_max > 0 ? y_max : 1.0) {
    std::size_t longest = 0;
    for (const GroupStatistics& g : groups) longest = std::max(longest, groupLabel(g).size());
    right_ = 50.0 + 7.0 * static_cast<double>(longest);  // about 7 px a character at 12 px
    width_ = kLeft + kPlotWidth + right_;
    out_ << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width_ << "\" height=\""
         << kHeight << "\" font-family=\"sans-serif\" font-size=\"12\">\n"
         << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
    text(kLeft + kPlotWidth / 2, 22, title, "middle", 15);
    out_ << "<text transform=\"translate(16," << (kTop + plotHeight() / 2)
         << ") rotate(-90)\" text-anchor=\"middle\">" << escape(y_label) << "</text>\n";
    for (int i = 0; i <= 5; ++i) {  // y ticks and grid
      const double v = y_max_ * i / 5.0;
      line(kLeft, y(v), width_ - right_, y(v), "#ddd");
      text(kLeft - 6, y(v) + 4, number(v), "end");
    }
    line(kLeft, kTop, kLeft, kHeight - kBottom, "black");
    line(kLeft, kHeight - kBottom, width_ - right_, kHeight - kBottom, "black");
  }
  double plotWidth() const { return width_ - kLeft - right_; }
  double plotHeight() const { return kHeight - kTop - kBottom; }
  double y(double v) const {
    return kHeight - kBottom - plotHeight() * std::min(v, y_max_) / y_max_;
  }
  void line(double x1, double y1, double x2, double y2, const std::string& stroke) {
    out_ << "<line x1=\"" << x1 << "\" y1=\"" << y1 << "\" x2=\"" << x2 << "\" y2=\"" << y2
         << "\" stroke=\"" << stroke << "\"/>\n";
  }
  void rect(double x, double top, double w, double h, const std::string& fill,
            const std::string& title) {
    out_ << "<rect x=\"" << x << "\" y=\"" << top << "\" width=\"" << w << "\" height=\""
         << std::max(0.0, h) << "\" fill=\"" << fill << "\" fill-opacity=\"0.8\"><title>"
         << escape(title) << "</title></rect>\n";
  }
  void text(double x, double y_px, const std::string& s, const std::string& anchor = "start",
            int size = 12) {
    out_ << "<text x=\"" << x << "\" y=\"" << y_px << "\" text-anchor=\"" << anchor
         << "\" font-size=\"" << size << "\">" << escape(s) << "</text>\n";
  }
  void legend(const std::vector<GroupStatistics>& groups) {
    for (std::size_t g = 0; g < groups.size(); ++g) {
      const double top = kTop + 18.0 * static_cast<double>(g);
      rect(width_ - right_ + 12, top, 12, 12, colour(g), groupLabel(groups[g]));
      text(width_ - right_ + 30, top + 11, groupLabel(groups[g]));
    }
  }
  void save(const std::string& path) {
    out_ << "</svg>\n";
    std::ofstream file(path);
    if (!file || !(file << out_.str())) throw std::runtime_error("cannot write the plot " + path);
  }

 private:
  double y_max_;
  double right_ = 0.0;  // the right margin, the legend's
  double width_ = 0.0;
  std::ostringstream out_;
};

std::vector<std::string> classNames(const std::vector<GroupStatistics>& groups) {
  std::vector<std::string> names;
  for (const GroupStatistics& g : groups) {
    for (const auto& [name, c] : g.classes) {
      if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
    }
  }
  return names;
}

void successByClass(const std::vector<GroupStatistics>& groups, const std::string& path) {
  Canvas canvas("Parts placed by class (95% Wilson interval)", "placed (%)", 100.0, groups);
  const std::vector<std::string> classes = classNames(groups);
  const double slot =
      canvas.plotWidth() / static_cast<double>(std::max<std::size_t>(1, classes.size()));
  const double bar = slot * 0.8 / static_cast<double>(std::max<std::size_t>(1, groups.size()));
  for (std::size_t k = 0; k < classes.size(); ++k) {
    const double x0 = kLeft + slot * static_cast<double>(k) + slot * 0.1;
    canvas.text(x0 + slot * 0.4, kHeight - kBottom + 16, classes[k], "middle");
    for (std::size_t g = 0; g < groups.size(); ++g) {
      auto it = groups[g].classes.find(classes[k]);
      if (it == groups[g].classes.end() || it->second.total == 0) continue;
      const ClassStatistics& c = it->second;
      const double rate = 100.0 * c.placed / c.total;
      const double x = x0 + bar * static_cast<double>(g);
      canvas.rect(
          x, canvas.y(rate), bar * 0.9, canvas.y(0) - canvas.y(rate), colour(g),
          groupLabel(groups[g]) + ": " + std::to_string(c.placed) + "/" + std::to_string(c.total));
      const double mid = x + bar * 0.45;
      canvas.line(mid, canvas.y(100.0 * c.success.low), mid, canvas.y(100.0 * c.success.high),
                  "black");
      canvas.line(mid - 4, canvas.y(100.0 * c.success.low), mid + 4,
                  canvas.y(100.0 * c.success.low), "black");
      canvas.line(mid - 4, canvas.y(100.0 * c.success.high), mid + 4,
                  canvas.y(100.0 * c.success.high), "black");
    }
  }
  canvas.legend(groups);
  canvas.save(path);
}

void trialTimeHistogram(const std::vector<GroupStatistics>& groups, const std::string& path) {
  double lo = 1e300, hi = -1e300;
  for (const GroupStatistics& g : groups) {
    for (double t : g.trial_times) {
      lo = std::min(lo, t / 60.0);
      hi = std::max(hi, t / 60.0);
    }
  }
  if (lo > hi) lo = hi = 0.0;
  const int bins = 12;
  const double low = std::floor(lo), width = std::max(1.0, std::ceil(hi) - low) / bins;
  std::vector<std::vector<int>> counts(groups.size(), std::vector<int>(bins, 0));
  int most = 1;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    for (double t : groups[g].trial_times) {
      const int b = std::clamp(static_cast<int>((t / 60.0 - low) / width), 0, bins - 1);
      most = std::max(most, ++counts[g][static_cast<std::size_t>(b)]);
    }
  }
  Canvas canvas("Time per trial", "trials", most, groups);
  const double slot = canvas.plotWidth() / bins;
  const double bar = slot * 0.9 / static_cast<double>(std::max<std::size_t>(1, groups.size()));
  for (int b = 0; b <= bins; b += 2) {
    canvas.text(kLeft + slot * b, kHeight - kBottom + 16, number(low + width * b), "middle");
  }
  canvas.text(kLeft + canvas.plotWidth() / 2, kHeight - 18, "simulated time per trial (min)",
              "middle");
  for (std::size_t g = 0; g < groups.size(); ++g) {
    for (int b = 0; b < bins; ++b) {
      const int n = counts[g][static_cast<std::size_t>(b)];
      if (n == 0) continue;
      const double x = kLeft + slot * b + slot * 0.05 + bar * static_cast<double>(g);
      canvas.rect(x, canvas.y(n), bar, canvas.y(0) - canvas.y(n), colour(g),
                  groupLabel(groups[g]) + ": " + std::to_string(n) + " trial(s)");
    }
  }
  canvas.legend(groups);
  canvas.save(path);
}

void classTimeBoxplot(const std::vector<GroupStatistics>& groups, const std::string& path) {
  const std::vector<std::string> classes = classNames(groups);
  double most = 1.0;
  for (const GroupStatistics& g : groups) {
    for (const auto& [name, c] : g.classes) most = std::max(most, c.time_s.max / 60.0);
  }
  Canvas canvas("Time per class and trial (box: quartiles, whiskers: min and max)",
                "time in the class's subtree (min)", std::ceil(most), groups);
  const double slot =
      canvas.plotWidth() / static_cast<double>(std::max<std::size_t>(1, classes.size()));
  const double box = slot * 0.8 / static_cast<double>(std::max<std::size_t>(1, groups.size()));
  auto quantile = [](std::vector<double> v, double q) {
    std::sort(v.begin(), v.end());
    const double at = q * static_cast<double>(v.size() - 1);
    const std::size_t i = static_cast<std::size_t>(at);
    return i + 1 < v.size() ? v[i] + (v[i + 1] - v[i]) * (at - static_cast<double>(i)) : v[i];
  };
  for (std::size_t k = 0; k < classes.size(); ++k) {
    const double x0 = kLeft + slot * static_cast<double>(k) + slot * 0.1;
    canvas.text(x0 + slot * 0.4, kHeight - kBottom + 16, classes[k], "middle");
    for (std::size_t g = 0; g < groups.size(); ++g) {
      auto it = groups[g].classes.find(classes[k]);
      if (it == groups[g].classes.end() || it->second.times.empty()) continue;
      std::vector<double> minutes;
      for (double t : it->second.times) minutes.push_back(t / 60.0);
      const double q1 = quantile(minutes, 0.25), q2 = quantile(minutes, 0.5),
                   q3 = quantile(minutes, 0.75);
      const double mn = *std::min_element(minutes.begin(), minutes.end());
      const double mx = *std::max_element(minutes.begin(), minutes.end());
      const double x = x0 + box * static_cast<double>(g), mid = x + box * 0.45;
      canvas.line(mid, canvas.y(mn), mid, canvas.y(mx), "black");
      // At least 3 px tall, so that a group of one trial still shows its colour.
      canvas.rect(x, canvas.y(q3) - 1.5, box * 0.9, canvas.y(q1) - canvas.y(q3) + 3.0, colour(g),
                  groupLabel(groups[g]) + ": median " + number(q2) + " min");
      canvas.line(x, canvas.y(q2), x + box * 0.9, canvas.y(q2), "black");
    }
  }
  canvas.legend(groups);
  canvas.save(path);
}

}  // namespace

std::string groupLabel(const GroupStatistics& group) {
  std::string label;
  for (const auto& [field, value] : group.key)
    label += (label.empty() ? "" : " ") + field + "=" + value;
  return label.empty() ? "all trials" : label;
}

std::vector<std::string> writeReportPlots(const std::vector<GroupStatistics>& groups,
                                          const std::string& dir) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error)
    throw std::runtime_error("cannot create the plot folder " + dir + ": " + error.message());
  const std::filesystem::path folder(dir);
  std::vector<std::string> files = {(folder / "success_by_class.svg").string(),
                                    (folder / "trial_time_histogram.svg").string(),
                                    (folder / "class_time_boxplot.svg").string()};
  successByClass(groups, files[0]);
  trialTimeHistogram(groups, files[1]);
  classTimeBoxplot(groups, files[2]);
  return files;
}

}  // namespace evb::server
