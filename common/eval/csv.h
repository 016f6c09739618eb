// Reading the metrics CSV files the learner writes (rl/metrics.h): named columns as numbers.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace uavmec::eval {

// The named columns of a CSV whose first row is its header. Throws std::runtime_error naming the
// file (and the row) when it cannot be opened, is empty, lacks a column or has a ragged row.
std::map<std::string, std::vector<double>> ReadCsvColumns(const std::string& path,
                                                          const std::vector<std::string>& names);

}  // namespace uavmec::eval
