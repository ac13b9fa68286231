#include "server/mission/operator_mode.h"

namespace evb::mission {

std::string_view toString(OperatorMode mode) {
  switch (mode) {
    case OperatorMode::kNone:
      return "none";
    case OperatorMode::kSim:
      return "sim";
    case OperatorMode::kWeb:
      return "web";
    case OperatorMode::kAssist:
      return "assist";
  }
  return "none";
}

std::optional<OperatorMode> parseOperatorMode(std::string_view word) {
  for (OperatorMode mode :
       {OperatorMode::kNone, OperatorMode::kSim, OperatorMode::kWeb, OperatorMode::kAssist}) {
    if (word == toString(mode)) return mode;
  }
  if (word == "auto") return OperatorMode::kSim;
  return std::nullopt;
}

std::string_view operatorModeWords() { return "none, sim, web, assist"; }

}  // namespace evb::mission
