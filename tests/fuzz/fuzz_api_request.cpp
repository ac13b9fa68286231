// Fuzz target: the REST API's request-body parsers (POST /api/runs and the operator's clicks,
// and the generic body reader the command endpoints use). Any bytes either parse or throw
// ApiError (answered as a 4xx JSON error); anything else would be a 500 or a crash. The error's
// JSON must serialise, since the server sends it (invalid UTF-8 from the body included).
#include <cstdint>
#include <string>
#include <vector>

#include "server/api/api.h"

namespace {

void answer(const evb::server::ApiError& error) {
  (void)evb::server::dumpJson(evb::server::errorJson(error.code, error.what(), error.where));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string body(reinterpret_cast<const char*>(data), size);
  static const std::vector<std::string> scenarios = {"case_a", "case_b", "mini"};
  try {
    (void)evb::server::parseRunConfig(body, scenarios, "/nonexistent");
  } catch (const evb::server::ApiError& error) {
    answer(error);
  }
  try {
    (void)evb::server::parseOperatorPoints(body, 640, 480, 4);
    (void)evb::server::parseOperatorPoints(body, 640, 480, evb::server::kAnyPointCount);
  } catch (const evb::server::ApiError& error) {
    answer(error);
  }
  try {
    (void)evb::server::parseBodyObject(body, {}, true);
  } catch (const evb::server::ApiError& error) {
    answer(error);
  }
  return 0;
}
