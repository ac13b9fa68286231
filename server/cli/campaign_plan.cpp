// Reading a campaign plan (campaign_plan.h): the JSON checked field by field, every scenario and
// tree loaded once, the product expanded into trials.
#include "server/cli/campaign_plan.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "bt/factory.h"
#include "bt/skills/skills.h"
#include "server/mission/operator_mode.h"
#include "sim/scenario.h"

namespace evb::server {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr std::size_t kMaxTrials = 1000000;
constexpr const char* kGenPrefix = "gen:";

bool isDigits(const std::string& text) {
  return !text.empty() && std::all_of(text.begin(), text.end(),
                                      [](unsigned char c) { return c >= '0' && c <= '9'; });
}

// Names the place of a problem: the file, the JSON pointer and the line of the offending text
// (found by looking for the pointer's keys, then the value's text, in order; good enough to point
// a person at the right line of a hand-written plan).
class Locator {
 public:
  Locator(const std::string& text, std::string path) : text_(text), path_(std::move(path)) {}

  [[noreturn]] void fail(const std::string& pointer, const std::string& message,
                         const json* value = nullptr) const {
    std::string where = path_ + ": " + (pointer.empty() ? "/" : pointer);
    const std::size_t line = lineOf(pointer, value);
    if (line > 0) where += " (line " + std::to_string(line) + ")";
    throw PlanError(where + ": " + message);
  }

 private:
  std::size_t lineOf(const std::string& pointer, const json* value) const {
    std::size_t at = 0;
    std::stringstream segments(pointer);
    std::string segment;
    bool found_any = false;
    while (std::getline(segments, segment, '/')) {
      if (segment.empty() || isDigits(segment)) continue;
      const std::size_t next = text_.find("\"" + segment + "\"", at);
      if (next == std::string::npos) break;
      at = next;
      found_any = true;
    }
    if (value != nullptr && (value->is_string() || value->is_number())) {
      const std::size_t next = text_.find(value->dump(), at);
      if (next != std::string::npos) {
        at = next;
        found_any = true;
      }
    }
    if (!found_any) return 0;
    return 1 + static_cast<std::size_t>(std::count(text_.begin(), text_.begin() + at, '\n'));
  }

  const std::string& text_;
  std::string path_;
};

// A list field: an array, or a single value standing for a list of one; none if it is absent.
std::vector<std::pair<std::string, const json*>> listOf(const json& doc, const std::string& key) {
  std::vector<std::pair<std::string, const json*>> items;
  if (!doc.contains(key)) return items;
  const json& value = doc.at(key);
  if (value.is_array()) {
    for (std::size_t i = 0; i < value.size(); ++i) {
      items.emplace_back("/" + key + "/" + std::to_string(i), &value[i]);
    }
  } else {
    items.emplace_back("/" + key, &value);
  }
  return items;
}

// "a-b" or "a" as two unsigned numbers; false when it is neither.
bool parseRange(const std::string& text, std::uint64_t& first, std::uint64_t& last) {
  const std::size_t dash = text.find('-');
  auto number = [](const std::string& digits, std::uint64_t& out) {
    if (digits.size() > 19 || !isDigits(digits)) return false;
    out = std::stoull(digits);
    return true;
  };
  if (dash == std::string::npos) {
    if (!number(text, first)) return false;
    last = first;
    return true;
  }
  return number(text.substr(0, dash), first) && number(text.substr(dash + 1), last);
}

// A relative path resolves against the plan's folder first, then the project's assets/.
std::string resolveFile(const std::string& file, const fs::path& plan_dir,
                        const std::string& source_root) {
  const fs::path given(file);
  if (given.is_absolute()) return fs::exists(given) ? given.lexically_normal().string() : "";
  for (const fs::path& base : {plan_dir, fs::path(source_root) / "assets"}) {
    const fs::path candidate = fs::absolute(base / given).lexically_normal();
    if (fs::exists(candidate)) return candidate.string();
  }
  return "";
}

std::string shippedScenarios(const std::string& source_root) {
  std::vector<std::string> names;
  std::error_code error;
  for (const auto& entry :
       fs::directory_iterator(fs::path(source_root) / "assets" / "scenarios", error)) {
    if (entry.path().extension() == ".json") names.push_back(entry.path().stem().string());
  }
  std::sort(names.begin(), names.end());
  std::string out;
  for (const std::string& name : names) out += (out.empty() ? "" : ", ") + name;
  return out;
}

struct ScenarioChoice {
  std::string label;
  std::string path;  // what the Run loads
};

struct TreeChoice {
  std::string label;  // "" for the scenario's own
  std::string file;
};

}  // namespace

RunRecord CampaignTrial::record() const {
  RunRecord r;
  r.scenario = scenario;
  r.operator_mode = operator_mode;
  r.operator_fault_probability = operator_faults;
  r.tree = tree;
  r.source = "campaign";
  return r;
}

std::vector<CampaignTrial> CampaignPlan::chunk(int k) const {
  const std::size_t first =
      static_cast<std::size_t>(k) * static_cast<std::size_t>(trials_per_chunk);
  if (k < 0 || first >= trials.size()) return {};
  const std::size_t last =
      std::min(trials.size(), first + static_cast<std::size_t>(trials_per_chunk));
  return {trials.begin() + static_cast<std::ptrdiff_t>(first),
          trials.begin() + static_cast<std::ptrdiff_t>(last)};
}

int CampaignPlan::chunkCount() const {
  return static_cast<int>((trials.size() + static_cast<std::size_t>(trials_per_chunk) - 1) /
                          static_cast<std::size_t>(trials_per_chunk));
}

CampaignPlan loadCampaignPlan(const std::string& path, const std::string& source_root) {
  std::ifstream in(path);
  if (!in) throw PlanError(path + ": cannot read the plan file");
  std::stringstream text;
  text << in.rdbuf();
  return parseCampaignPlan(text.str(), path, source_root);
}

CampaignPlan parseCampaignPlan(const std::string& text, const std::string& path,
                               const std::string& source_root) {
  const Locator locate(text, path);
  json doc;
  try {
    doc = json::parse(text, nullptr, true, /*ignore_comments=*/true);
  } catch (const json::parse_error& error) {
    // nlohmann's message says where ("at line 3, column 5"); the prefix is left out.
    std::string message = error.what();
    const std::size_t start = message.find("parse error");
    throw PlanError(path + ": not JSON: " + message.substr(start == std::string::npos ? 0 : start));
  }
  if (!doc.is_object()) locate.fail("", "a plan is a JSON object (docs/campaigns.md)");
  static const std::set<std::string> kFields = {"name",  "description",      "scenarios",
                                                "trees", "operators",        "operator_faults",
                                                "seeds", "trials_per_chunk", "slurm"};
  for (const auto& [key, value] : doc.items()) {
    if (!kFields.contains(key)) {
      std::string known;
      for (const std::string& field : kFields) known += (known.empty() ? "" : ", ") + field;
      locate.fail("/" + key, "unknown field '" + key + "' (a plan has: " + known + ")");
    }
  }
  for (const char* required : {"scenarios", "seeds"}) {
    if (!doc.contains(required)) locate.fail(std::string("/") + required, "missing (required)");
  }
  CampaignPlan plan;
  plan.path = path;
  const fs::path plan_dir = fs::absolute(fs::path(path)).parent_path();
  if (doc.contains("name")) {
    if (!doc["name"].is_string()) locate.fail("/name", "must be a string", &doc["name"]);
    plan.name = doc["name"].get<std::string>();
  }
  if (doc.contains("description") && !doc["description"].is_string()) {
    locate.fail("/description", "must be a string");
  }

  // Scenarios: shipped names, paths, generated layouts (gen:S or gen:S1-S2).
  std::vector<ScenarioChoice> scenarios;
  std::set<std::string> scenario_labels;
  for (const auto& [pointer, value] : listOf(doc, "scenarios")) {
    if (!value->is_string() || value->get<std::string>().empty()) {
      locate.fail(pointer, "a scenario is a name (mini), a path or gen:S / gen:S1-S2", value);
    }
    const std::string name = value->get<std::string>();
    std::vector<ScenarioChoice> choices;
    if (name.rfind(kGenPrefix, 0) == 0) {
      std::uint64_t first = 0, last = 0;
      if (!parseRange(name.substr(4), first, last) || last < first) {
        locate.fail(pointer, "'" + name + "': a generated layout is gen:S or gen:S1-S2 (S1 <= S2)",
                    value);
      }
      if (last - first >= kMaxTrials)
        locate.fail(pointer, "'" + name + "': too many layouts", value);
      for (std::uint64_t s = first; s <= last; ++s) {
        const std::string one = kGenPrefix + std::to_string(s);
        choices.push_back({one, one});
      }
    } else if (name.find('/') != std::string::npos ||
               (name.size() > 5 && name.substr(name.size() - 5) == ".json")) {
      const std::string file = resolveFile(name, plan_dir, source_root);
      if (file.empty()) {
        locate.fail(pointer,
                    "no scenario file '" + name + "' (looked beside the plan and in assets/)",
                    value);
      }
      choices.push_back({name, file});
    } else {
      if (!fs::exists(sim::scenarioPath(name, source_root))) {
        locate.fail(pointer,
                    "unknown scenario '" + name + "' (shipped: " + shippedScenarios(source_root) +
                        "; or a path to a scenario JSON, or gen:S)",
                    value);
      }
      choices.push_back({name, name});
    }
    for (const ScenarioChoice& choice : choices) {
      if (!scenario_labels.insert(choice.label).second) {
        locate.fail(pointer, "scenario '" + choice.label + "' is listed twice", value);
      }
      // Loaded once here, so that a broken layout stops the plan rather than its trials. A
      // generated layout is checked as it is made, when the campaign writes it into its folder.
      if (choice.path.rfind(kGenPrefix, 0) != 0) {
        try {
          sim::loadScenario(sim::scenarioPath(choice.path, source_root), source_root + "/assets");
        } catch (const std::exception& error) {
          locate.fail(pointer, "scenario '" + choice.label + "' does not load: " + error.what(),
                      value);
        }
      }
      scenarios.push_back(choice);
    }
  }

  // Tree variants: "default" (the scenario's own), a BT XML path, or {"name", "file"}.
  std::vector<TreeChoice> trees;
  if (!doc.contains("trees")) trees.push_back({"", ""});
  std::set<std::string> tree_labels;
  std::unique_ptr<bt::Factory> factory;
  for (const auto& [pointer, value] : listOf(doc, "trees")) {
    TreeChoice choice;
    std::string file;
    if (value->is_string() && value->get<std::string>() == "default") {
      if (!tree_labels.insert("").second) locate.fail(pointer, "'default' is listed twice", value);
      trees.push_back({"", ""});
      continue;
    }
    if (value->is_string()) {
      file = value->get<std::string>();
      choice.label = file;
    } else if (value->is_object()) {
      for (const auto& [key, item] : value->items()) {
        if (key != "name" && key != "file") {
          locate.fail(pointer + "/" + key, "unknown field '" + key + "' (a tree has: name, file)");
        }
      }
      if (!value->contains("file") || !(*value)["file"].is_string()) {
        locate.fail(pointer + "/file", "a tree variant names its BT XML file");
      }
      file = (*value)["file"].get<std::string>();
      choice.label = value->contains("name") && (*value)["name"].is_string()
                         ? (*value)["name"].get<std::string>()
                         : file;
    } else {
      locate.fail(pointer, "a tree is \"default\", a BT XML path or {\"name\", \"file\"}", value);
    }
    if (choice.label.empty() || choice.label == "default") {
      locate.fail(pointer, "a tree variant's name must not be empty or 'default'", value);
    }
    if (!tree_labels.insert(choice.label).second) {
      locate.fail(pointer, "tree '" + choice.label + "' is listed twice", value);
    }
    choice.file = resolveFile(file, plan_dir, source_root);
    if (choice.file.empty()) {
      locate.fail(pointer, "no tree file '" + file + "' (looked beside the plan and in assets/)",
                  value);
    }
    if (!factory) {
      // The robot's skills, for their models only, as `evbsort tree validate` checks a file.
      factory = std::make_unique<bt::Factory>();
      skills::registerSkills(*factory, nullptr);
    }
    const std::vector<bt::Diagnostic> diagnostics = factory->validateFile(choice.file);
    if (!diagnostics.empty()) {
      locate.fail(
          pointer,
          "tree '" + choice.label + "' is not valid: " + diagnostics.front().toString() +
              (diagnostics.size() > 1 ? " (and " + std::to_string(diagnostics.size() - 1) + " more)"
                                      : ""),
          value);
    }
    trees.push_back(choice);
  }

  // Operator modes: what `evbsort run --operator` takes (a campaign has no person at a page).
  std::vector<std::string> operators;
  if (!doc.contains("operators"))
    operators.push_back(std::string(mission::toString(mission::OperatorMode::kNone)));
  for (const auto& [pointer, value] : listOf(doc, "operators")) {
    const std::string word = value->is_string() ? value->get<std::string>() : value->dump();
    const std::optional<mission::OperatorMode> mode = mission::parseOperatorMode(word);
    if (!mode) {
      locate.fail(pointer,
                  "unknown operator '" + word + "' (" + std::string(mission::operatorModeWords()) +
                      "; a campaign takes none or sim)",
                  value);
    }
    if (*mode != mission::OperatorMode::kNone && *mode != mission::OperatorMode::kSim) {
      locate.fail(pointer,
                  "operator '" + word +
                      "' needs a person at the page; a campaign runs unattended (none or sim)",
                  value);
    }
    const std::string canonical(mission::toString(*mode));
    if (std::find(operators.begin(), operators.end(), canonical) != operators.end()) {
      locate.fail(pointer, "operator '" + canonical + "' is listed twice", value);
    }
    operators.push_back(canonical);
  }

  std::vector<double> faults;
  if (!doc.contains("operator_faults")) faults.push_back(0.0);
  for (const auto& [pointer, value] : listOf(doc, "operator_faults")) {
    if (!value->is_number() || value->get<double>() < 0.0 || value->get<double>() > 1.0) {
      locate.fail(pointer, "an operator fault rate is a probability in [0, 1]", value);
    }
    faults.push_back(value->get<double>());
  }

  // Seeds: numbers and "S1-S2" ranges.
  std::vector<std::uint64_t> seeds;
  std::set<std::uint64_t> seen;
  for (const auto& [pointer, value] : listOf(doc, "seeds")) {
    std::uint64_t first = 0, last = 0;
    if (value->is_number_unsigned()) {
      first = last = value->get<std::uint64_t>();
    } else if (!value->is_string() || !parseRange(value->get<std::string>(), first, last) ||
               last < first) {
      locate.fail(pointer, "a seed is a number >= 0 or a range \"S1-S2\" (S1 <= S2)", value);
    }
    if (last - first >= kMaxTrials) locate.fail(pointer, "too many seeds", value);
    for (std::uint64_t s = first; s <= last; ++s) {
      if (!seen.insert(s).second)
        locate.fail(pointer, "seed " + std::to_string(s) + " is listed twice", value);
      seeds.push_back(s);
    }
  }
  if (seeds.empty()) locate.fail("/seeds", "no seeds");
  if (scenarios.empty()) locate.fail("/scenarios", "no scenarios");
  if (trees.empty()) locate.fail("/trees", "no trees");
  if (operators.empty()) locate.fail("/operators", "no operators");
  if (faults.empty()) locate.fail("/operator_faults", "no fault rates");

  if (doc.contains("trials_per_chunk")) {
    const json& value = doc["trials_per_chunk"];
    if (!value.is_number_integer() || value.get<std::int64_t>() < 1 ||
        value.get<std::int64_t>() > 100000) {
      locate.fail("/trials_per_chunk", "a whole number of trials, at least 1", &value);
    }
    plan.trials_per_chunk = value.get<int>();
  }
  if (doc.contains("slurm")) {
    const json& slurm = doc["slurm"];
    if (!slurm.is_object()) locate.fail("/slurm", "an object (cpus_per_task, time, sbatch_args)");
    for (const auto& [key, value] : slurm.items()) {
      const std::string pointer = "/slurm/" + key;
      if (key == "cpus_per_task") {
        if (!value.is_number_integer() || value.get<std::int64_t>() < 1 ||
            value.get<std::int64_t>() > 1024) {
          locate.fail(pointer, "a whole number of CPUs, at least 1", &value);
        }
        plan.slurm.cpus_per_task = value.get<int>();
      } else if (key == "time") {
        if (!value.is_string() || value.get<std::string>().empty()) {
          locate.fail(pointer, "a time limit as sbatch --time takes it (\"02:00:00\")", &value);
        }
        plan.slurm.time_limit = value.get<std::string>();
      } else if (key == "sbatch_args") {
        if (!value.is_array()) locate.fail(pointer, "a list of sbatch arguments", &value);
        for (std::size_t i = 0; i < value.size(); ++i) {
          if (!value[i].is_string()) {
            locate.fail(pointer + "/" + std::to_string(i), "an sbatch argument is a string",
                        &value[i]);
          }
          plan.slurm.sbatch_args.push_back(value[i].get<std::string>());
        }
      } else {
        locate.fail(pointer,
                    "unknown field '" + key + "' (slurm has: cpus_per_task, time, sbatch_args)");
      }
    }
  }

  const std::size_t count =
      scenarios.size() * trees.size() * operators.size() * faults.size() * seeds.size();
  if (count > kMaxTrials) {
    locate.fail("", std::to_string(count) + " trials: more than a campaign takes (" +
                        std::to_string(kMaxTrials) + ")");
  }
  // Seeds innermost: a chunk holds consecutive seeds of one scenario, tree and operator, which a
  // store records as one run.
  for (const ScenarioChoice& scenario : scenarios) {
    for (const TreeChoice& tree : trees) {
      for (const std::string& mode : operators) {
        for (double rate : faults) {
          for (std::uint64_t seed : seeds) {
            plan.trials.push_back(CampaignTrial{scenario.label, scenario.path, mode, rate,
                                                tree.label, tree.file, seed});
          }
        }
      }
    }
  }
  return plan;
}

}  // namespace evb::server
