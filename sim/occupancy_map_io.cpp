// map_server PGM + YAML reading and writing.
#include "sim/occupancy_map_io.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace evb::sim {
namespace {

std::string lineWhere(int line) { return "line " + std::to_string(line); }

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r'))
    s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

// Removes a trailing "# comment" that is not inside quotes.
std::string_view stripComment(std::string_view s) {
  char quote = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (quote) {
      if (c == quote) quote = 0;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '#' && (i == 0 || s[i - 1] == ' ' || s[i - 1] == '\t')) {
      return s.substr(0, i);
    }
  }
  return s;
}

bool parseDouble(std::string_view text, double& value) {
  text = trim(text);
  if (text.empty()) return false;
  if (text.front() == '+') text.remove_prefix(1);
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  return ec == std::errc() && ptr == text.data() + text.size() && std::isfinite(value);
}

std::string unquote(std::string_view v) {
  if (v.size() >= 2 && (v.front() == '"' || v.front() == '\'') && v.back() == v.front()) {
    return std::string(v.substr(1, v.size() - 2));
  }
  return std::string(v);
}

std::string formatNumber(double v) {
  char buffer[64];
  // Shortest text that reads back to the same double.
  const auto [ptr, ec] = std::to_chars(buffer, buffer + sizeof(buffer), v);
  return ec == std::errc() ? std::string(buffer, ptr) : std::to_string(v);
}

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioError(path, "", "cannot open the file for reading");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

void writeFile(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw ScenarioError(path, "", "cannot open the file for writing");
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw ScenarioError(path, "", "write failed");
}

}  // namespace

MapYaml parseMapYaml(std::string_view text, const std::string& file) {
  MapYaml meta;
  std::set<std::string> seen;
  int line_number = 0;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const std::size_t end = std::min(text.find('\n', pos), text.size());
    ++line_number;
    const std::string_view raw = text.substr(pos, end - pos);
    pos = end + 1;
    const std::string_view line = trim(stripComment(raw));
    if (line.empty() || line == "---") {
      if (end == text.size()) break;
      continue;
    }
    const std::string where = lineWhere(line_number);
    const std::size_t colon = line.find(':');
    if (colon == std::string_view::npos || colon == 0) {
      throw ScenarioError(file, where, "expected 'key: value', got '" + std::string(line) + "'");
    }
    const std::string key(trim(line.substr(0, colon)));
    const std::string_view value = trim(line.substr(colon + 1));
    if (!seen.insert(key).second) throw ScenarioError(file, where, "duplicate key '" + key + "'");
    auto number = [&](double lo, double hi, const char* expected) {
      double v = 0.0;
      if (!parseDouble(value, v) || v < lo || v > hi) {
        throw ScenarioError(file, where,
                            std::string("expected ") + expected + " for '" + key + "', got '" +
                                std::string(value) + "'");
      }
      return v;
    };
    if (key == "image") {
      meta.image = unquote(value);
      if (meta.image.empty()) throw ScenarioError(file, where, "expected a file name for 'image'");
    } else if (key == "resolution") {
      meta.resolution_m = number(1e-9, 1e9, "a positive number (metres per cell)");
    } else if (key == "origin") {
      if (value.size() < 2 || value.front() != '[' || value.back() != ']') {
        throw ScenarioError(file, where,
                            "expected 'origin: [x, y, yaw]', got '" + std::string(value) + "'");
      }
      std::vector<double> items;
      std::string_view inner = value.substr(1, value.size() - 2);
      while (true) {
        const std::size_t comma = inner.find(',');
        double v = 0.0;
        if (!parseDouble(inner.substr(0, comma), v)) {
          throw ScenarioError(
              file, where, "expected three numbers in 'origin', got '" + std::string(value) + "'");
        }
        items.push_back(v);
        if (comma == std::string_view::npos) break;
        inner.remove_prefix(comma + 1);
      }
      if (items.size() != 3) {
        throw ScenarioError(
            file, where,
            "expected three numbers [x, y, yaw] in 'origin', got " + std::to_string(items.size()));
      }
      meta.origin = {items[0], items[1], items[2]};
    } else if (key == "negate") {
      if (value == "0" || value == "false" || value == "False") {
        meta.negate = false;
      } else if (value == "1" || value == "true" || value == "True") {
        meta.negate = true;
      } else {
        throw ScenarioError(file, where,
                            "expected 0 or 1 for 'negate', got '" + std::string(value) + "'");
      }
    } else if (key == "occupied_thresh") {
      meta.occupied_thresh = number(0.0, 1.0, "a number in [0, 1]");
    } else if (key == "free_thresh") {
      meta.free_thresh = number(0.0, 1.0, "a number in [0, 1]");
    } else if (key == "mode") {
      meta.mode = unquote(value);
      if (meta.mode != "trinary" && meta.mode != "scale" && meta.mode != "raw") {
        throw ScenarioError(
            file, where,
            "expected 'trinary', 'scale' or 'raw' for 'mode', got '" + meta.mode + "'");
      }
    }  // other keys are ignored, as map_server does
    if (end == text.size()) break;
  }
  for (const char* required : {"image", "resolution", "origin"}) {
    if (!seen.count(required)) {
      throw ScenarioError(file, "", std::string("missing required key '") + required + "'");
    }
  }
  if (meta.free_thresh >= meta.occupied_thresh) {
    throw ScenarioError(file, "", "expected free_thresh < occupied_thresh");
  }
  return meta;
}

std::string formatMapYaml(const MapYaml& meta) {
  std::string out;
  out += "image: " + meta.image + "\n";
  out += "mode: " + meta.mode + "\n";
  out += "resolution: " + formatNumber(meta.resolution_m) + "\n";
  out += "origin: [" + formatNumber(meta.origin.x) + ", " + formatNumber(meta.origin.y) + ", " +
         formatNumber(meta.origin.yaw) + "]\n";
  out += std::string("negate: ") + (meta.negate ? "1" : "0") + "\n";
  out += "occupied_thresh: " + formatNumber(meta.occupied_thresh) + "\n";
  out += "free_thresh: " + formatNumber(meta.free_thresh) + "\n";
  return out;
}

std::string encodeMapPgm(const OccupancyGrid& grid) {
  if (grid.width <= 0 || grid.height <= 0 ||
      grid.cells.size() != static_cast<std::size_t>(grid.width) * grid.height) {
    throw std::invalid_argument("encodeMapPgm: the grid's cells do not match width * height");
  }
  std::string out = "P5\n# evbsort occupancy map, " + formatNumber(grid.resolution_m) +
                    " m/cell\n" + std::to_string(grid.width) + " " + std::to_string(grid.height) +
                    "\n255\n";
  const std::size_t header = out.size();
  out.resize(header + grid.cells.size());
  for (int row = 0; row < grid.height; ++row) {
    const int iy = grid.height - 1 - row;
    for (int ix = 0; ix < grid.width; ++ix) {
      const int v = grid.at(ix, iy);
      const unsigned char p = v >= 65 ? 0 : (v >= 0 && v <= 19) ? 254 : 205;
      out[header + static_cast<std::size_t>(row) * grid.width + ix] = static_cast<char>(p);
    }
  }
  return out;
}

OccupancyGrid decodeMapPgm(std::string_view bytes, const MapYaml& meta, const std::string& file) {
  std::size_t pos = 0;
  // Header tokens, skipping whitespace and comments.
  auto token = [&](const char* what) {
    while (pos < bytes.size()) {
      if (bytes[pos] == '#') {
        while (pos < bytes.size() && bytes[pos] != '\n') ++pos;
      } else if (std::isspace(static_cast<unsigned char>(bytes[pos]))) {
        ++pos;
      } else {
        break;
      }
    }
    const std::size_t start = pos;
    while (pos < bytes.size() && !std::isspace(static_cast<unsigned char>(bytes[pos])) &&
           bytes[pos] != '#') {
      ++pos;
    }
    if (start == pos)
      throw ScenarioError(file, "header", std::string("truncated: expected ") + what);
    return bytes.substr(start, pos - start);
  };
  auto integer = [&](const char* what, int lo, int hi) {
    const std::string_view t = token(what);
    int v = 0;
    const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || ptr != t.data() + t.size() || v < lo || v > hi) {
      throw ScenarioError(file, "header",
                          std::string("expected ") + what + " in [" + std::to_string(lo) + ", " +
                              std::to_string(hi) + "], got '" + std::string(t) + "'");
    }
    return v;
  };
  const std::string_view magic = token("the magic number P5 or P2");
  if (magic != "P5" && magic != "P2") {
    throw ScenarioError(
        file, "header",
        "expected a PGM image (magic P5 or P2), got '" + std::string(magic.substr(0, 8)) + "'");
  }
  const int width = integer("the width", 1, 1 << 16);
  const int height = integer("the height", 1, 1 << 16);
  const int maxval = integer("the maximum value (8-bit PGM)", 1, 255);
  const std::size_t count = static_cast<std::size_t>(width) * height;
  std::vector<int> pixels(count);
  if (magic == "P5") {
    ++pos;  // the single whitespace after maxval
    if (bytes.size() < pos + count) {
      throw ScenarioError(file, "pixel data",
                          "truncated: expected " + std::to_string(count) + " bytes, got " +
                              std::to_string(bytes.size() > pos ? bytes.size() - pos : 0));
    }
    for (std::size_t i = 0; i < count; ++i) pixels[i] = static_cast<unsigned char>(bytes[pos + i]);
  } else {
    for (std::size_t i = 0; i < count; ++i) pixels[i] = integer("a pixel value", 0, maxval);
  }
  OccupancyGrid grid;
  grid.resolution_m = meta.resolution_m;
  grid.origin = meta.origin;
  grid.width = width;
  grid.height = height;
  grid.cells.resize(count);
  for (int row = 0; row < height; ++row) {
    const int iy = height - 1 - row;
    for (int ix = 0; ix < width; ++ix) {
      int p = pixels[static_cast<std::size_t>(row) * width + ix];
      if (meta.negate) p = maxval - p;
      std::int8_t value;
      if (meta.mode == "raw") {
        value = static_cast<std::int8_t>(p <= 100 ? p : -1);
      } else {
        const double occ = static_cast<double>(maxval - p) / maxval;
        if (occ > meta.occupied_thresh) {
          value = 100;
        } else if (occ < meta.free_thresh) {
          value = 0;
        } else if (meta.mode == "scale") {
          value = static_cast<std::int8_t>(std::lround(99.0 * (occ - meta.free_thresh) /
                                                       (meta.occupied_thresh - meta.free_thresh)));
        } else {
          value = -1;
        }
      }
      grid.cells[static_cast<std::size_t>(iy) * width + ix] = value;
    }
  }
  return grid;
}

void saveOccupancyMap(const OccupancyGrid& grid, const std::string& yaml_path) {
  if (grid.origin.yaw != 0.0) {
    throw ScenarioError(yaml_path, "", "only maps with origin yaw 0 are written");
  }
  const std::filesystem::path yaml(yaml_path);
  std::filesystem::path image = yaml;
  image.replace_extension(".pgm");
  MapYaml meta;
  meta.image = image.filename().string();
  meta.resolution_m = grid.resolution_m;
  meta.origin = grid.origin;
  writeFile(image.string(), encodeMapPgm(grid));
  writeFile(yaml_path, formatMapYaml(meta));
}

OccupancyGrid loadOccupancyMap(const std::string& yaml_path) {
  const MapYaml meta = parseMapYaml(readFile(yaml_path), yaml_path);
  std::filesystem::path image(meta.image);
  if (image.is_relative()) image = std::filesystem::path(yaml_path).parent_path() / image;
  if (image.extension() != ".pgm") {
    throw ScenarioError(yaml_path, "image", "expected a .pgm image, got '" + meta.image + "'");
  }
  return decodeMapPgm(readFile(image.string()), meta, image.string());
}

}  // namespace evb::sim
