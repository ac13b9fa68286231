// The plots of `evbsort report --plot DIR`, as standalone SVG files: success by class (with the
// 95% Wilson interval as error bars), a histogram of the time per trial, and a box plot of the
// time per class; one colour per group. SVG is text a browser, a paper or a diff reads as it is.
#pragma once

#include <string>
#include <vector>

#include "server/store/trial_statistics.h"

namespace evb::server {

/// Writes success_by_class.svg, trial_time_histogram.svg and class_time_boxplot.svg into `dir`
/// (created if needed); returns the files written. Throws std::runtime_error naming a file it
/// cannot write.
std::vector<std::string> writeReportPlots(const std::vector<GroupStatistics>& groups,
                                          const std::string& dir);

/// A group's label in legends and tables: "scenario=case_a operator=auto" ("all trials" if none).
std::string groupLabel(const GroupStatistics& group);

}  // namespace evb::server
