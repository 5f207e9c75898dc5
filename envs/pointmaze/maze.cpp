#include "envs/pointmaze/maze.h"

#include <cmath>
#include <queue>
#include <sstream>
#include <stdexcept>

namespace otql::pointmaze {

Maze::Maze(std::string name, std::vector<std::string> rows) : name_(std::move(name)), rows_(std::move(rows)) {
  if (rows_.empty() || rows_.front().empty()) throw std::invalid_argument(name_ + ": maze grid is empty");
  for (size_t i = 0; i < rows_.size(); ++i) {
    if (rows_[i].size() != rows_.front().size())
      throw std::invalid_argument(name_ + ": maze row " + std::to_string(i) + " has " +
                                  std::to_string(rows_[i].size()) + " cells, row 0 has " +
                                  std::to_string(rows_.front().size()));
    for (char ch : rows_[i])
      if (ch != '0' && ch != '1')
        throw std::invalid_argument(name_ + ": maze row " + std::to_string(i) + ": only 0 (free) and 1 (wall) allowed");
  }
}

bool Maze::free(int i, int j) const {
  return i >= 0 && j >= 0 && i < height() && j < width() && rows_[size_t(i)][size_t(j)] == '0';
}

std::vector<Cell> Maze::free_cells() const {
  std::vector<Cell> out;
  for (int i = 0; i < height(); ++i)
    for (int j = 0; j < width(); ++j)
      if (free(i, j)) out.push_back({i, j});
  return out;
}

void Maze::center(const Cell& c, double& x, double& y) {
  x = kCellSize * c.j - 4.0;
  y = kCellSize * c.i - 4.0;
}

Cell Maze::cell_at(double x, double y) const {
  return {int(std::lround((y + 4.0) / kCellSize)), int(std::lround((x + 4.0) / kCellSize))};
}

std::vector<int> Maze::bfs_distances(const Cell& goal) const {
  std::vector<int> dist(size_t(height() * width()), -1);
  if (!free(goal.i, goal.j)) return dist;
  std::queue<Cell> q;
  dist[size_t(goal.i * width() + goal.j)] = 0;
  q.push(goal);
  const int di[4] = {1, -1, 0, 0}, dj[4] = {0, 0, 1, -1};
  while (!q.empty()) {
    const Cell c = q.front();
    q.pop();
    for (int k = 0; k < 4; ++k) {
      const int ni = c.i + di[k], nj = c.j + dj[k];
      if (!free(ni, nj) || dist[size_t(ni * width() + nj)] >= 0) continue;
      dist[size_t(ni * width() + nj)] = dist[size_t(c.i * width() + c.j)] + 1;
      q.push({ni, nj});
    }
  }
  return dist;
}

// OGBench's point model (locomaze/assets/point.xml, maze.py): RK4 at 0.02 s, a sphere of
// density 100 and friction 1 0.5 0.5 resting on a floor plane (its contact sits at distance
// exactly 0, which MuJoCo excludes: it never produces a constraint row), two slide joints,
// walls as boxes of the cell size, 2 high. Gravity acts along z, which no joint moves.
std::vector<Cell> Maze::vertex_cells() const {
  std::vector<Cell> out;
  for (const Cell& c : free_cells()) {
    const bool up = free(c.i - 1, c.j), down = free(c.i + 1, c.j), left = free(c.i, c.j - 1), right = free(c.i, c.j + 1);
    const bool corridor = (up && down && !left && !right) || (left && right && !up && !down);
    if (!corridor) out.push_back(c);
  }
  return out;
}

std::string Maze::mjcf(double point_radius) const {
  std::ostringstream x;
  x.precision(17);  // the sphere's size and its body height must parse to the same double
  const double half = kCellSize / 2;
  x << "<mujoco model=\"pointmaze-" << name_ << "\">\n"
    << "  <compiler angle=\"radian\" inertiafromgeom=\"true\"/>\n"
    << "  <option timestep=\"0.02\" integrator=\"RK4\"/>\n"
    << "  <visual><global offwidth=\"512\" offheight=\"512\"/></visual>\n"  // rendering only (otql render, up to 512x512): no effect on physics
    << "  <default>\n"
    << "    <joint armature=\"0\" damping=\"0\" limited=\"false\"/>\n"
    << "    <geom condim=\"3\" conaffinity=\"0\" margin=\"0\" friction=\"1 0.5 0.5\" density=\"100\"/>\n"
    << "  </default>\n"
    << "  <worldbody>\n"
    << "    <geom name=\"floor\" type=\"plane\" pos=\"" << 2.0 * (width() - 3) << " " << 2.0 * (height() - 3)
    << " 0\" size=\"" << 2.0 * width() << " " << 2.0 * height() << " 0.2\" conaffinity=\"1\"/>\n";
  for (int i = 0; i < height(); ++i)
    for (int j = 0; j < width(); ++j) {
      if (free(i, j)) continue;
      double cx, cy;
      center({i, j}, cx, cy);
      x << "    <geom type=\"box\" pos=\"" << cx << " " << cy << " " << half / 2 << "\" size=\"" << half << " " << half
        << " " << half / 2 << "\" contype=\"1\" conaffinity=\"1\"/>\n";
    }
  x << "    <body name=\"point\" pos=\"0 0 " << point_radius << "\">\n"
    << "      <joint name=\"x\" type=\"slide\" axis=\"1 0 0\"/>\n"
    << "      <joint name=\"y\" type=\"slide\" axis=\"0 1 0\"/>\n"
    << "      <geom name=\"point\" type=\"sphere\" size=\"" << point_radius << "\" contype=\"1\"/>\n"
    << "    </body>\n"
    << "  </worldbody>\n"
    << "</mujoco>\n";
  return x.str();
}

const std::vector<MazeSpec>& reference_mazes() {
  static const std::vector<MazeSpec> specs{
      {"medium",
       {"11111111", "10011001", "10010001", "11000111", "10010001", "10100101", "10001001", "11111111"},
       {{{1, 1}, {6, 6}}, {{6, 1}, {1, 6}}, {{5, 3}, {4, 2}}, {{6, 5}, {6, 1}}, {{2, 6}, {1, 1}}}},
      {"large",
       {"111111111111", "100001000001", "101101010101", "100000010001", "101111011101", "100101000001",
        "110101010111", "100100010001", "111111111111"},
       {{{1, 1}, {7, 10}}, {{5, 4}, {7, 1}}, {{7, 4}, {1, 10}}, {{3, 8}, {5, 4}}, {{1, 1}, {5, 4}}}},
      {"giant",
       {"1111111111111111", "1010000001100001", "1010110101001101", "1000100100010001", "1011101111110101",
        "1000100010000101", "1110101001010111", "1000100100010001", "1010101111110101", "1011100010001101",
        "1000001000100001", "1111111111111111"},
       {{{1, 1}, {10, 14}}, {{1, 14}, {10, 1}}, {{8, 14}, {1, 1}}, {{8, 3}, {5, 12}}, {{5, 9}, {3, 8}}}},
  };
  return specs;
}

}  // namespace otql::pointmaze
