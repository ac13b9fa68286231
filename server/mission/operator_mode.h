// Who initialises the tracker on a part: the robot alone, a simulated person, a person at the web
// page, or the robot with a person confirming its proposals. One word per mode, the same on the
// command line, in the API, on the page and in the report.
#pragma once

#include <optional>
#include <string_view>

namespace evb::mission {

enum class OperatorMode {
  kNone,    // no person: the robot initialises its own tracker; a part it cannot is given up
  kSim,     // the robot first; the simulated person answers what it cannot initialise
  kWeb,     // a person clicks every part in the browser
  kAssist,  // the robot proposes, a person accepts with one click or corrects with clicks
};

/// "none", "sim", "web" or "assist".
std::string_view toString(OperatorMode mode);
/// Parses one of the words of toString; "auto" is accepted for "sim" (its name before the robot
/// could initialise itself). Nothing for any other word.
std::optional<OperatorMode> parseOperatorMode(std::string_view word);
/// The words toString gives, for error messages: "none, sim, web, assist".
std::string_view operatorModeWords();

/// Whether the robot tries to initialise the tracker itself before asking a person.
inline bool robotSelfInitialises(OperatorMode mode) { return mode != OperatorMode::kWeb; }

}  // namespace evb::mission
