#include "eval/csv.h"

#include <algorithm>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace uavmec::eval {

std::map<std::string, std::vector<double>> ReadCsvColumns(const std::string& path,
                                                          const std::vector<std::string>& names) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(path + " is empty");
  std::vector<std::string> header;
  std::stringstream hs(line);
  for (std::string h; std::getline(hs, h, ',');) header.push_back(h);
  std::map<std::string, int> index;
  for (const auto& n : names) {
    const auto it = std::find(header.begin(), header.end(), n);
    if (it == header.end()) throw std::runtime_error(path + " has no column '" + n + "'");
    index[n] = static_cast<int>(it - header.begin());
  }
  std::map<std::string, std::vector<double>> out;
  for (int row = 2; std::getline(in, line); ++row) {
    std::vector<std::string> cells;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) cells.push_back(c);
    if (cells.size() != header.size()) {
      throw std::runtime_error(path + ":" + std::to_string(row) + ": " +
                               std::to_string(cells.size()) + " cells, header has " +
                               std::to_string(header.size()));
    }
    for (const auto& [n, i] : index) out[n].push_back(std::stod(cells[i]));
  }
  return out;
}

}  // namespace uavmec::eval
