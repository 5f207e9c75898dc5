// Maze grids for the point-maze suite (modelled on OGBench's pointmaze; grids, tasks and
// constants from shared/pointmaze-reference.md). 1 = wall, 0 = free; cell (i, j) is row i,
// column j, centred at x = 4j − 4, y = 4i − 4.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace otql::pointmaze {

struct Cell {
  int i = 0, j = 0;
  bool operator==(const Cell& o) const { return i == o.i && j == o.j; }
};

class Maze {
 public:
  static constexpr double kCellSize = 4.0;

  // Throws std::invalid_argument naming `name` for ragged rows or characters other than 0/1.
  Maze(std::string name, std::vector<std::string> rows);

  const std::string& name() const { return name_; }
  int height() const { return int(rows_.size()); }
  int width() const { return int(rows_.front().size()); }
  bool free(int i, int j) const;
  std::vector<Cell> free_cells() const;
  // OGBench's goal cells for navigate data: free cells that are not straight corridor pieces
  // (free on exactly two opposite sides, walls on the other two).
  std::vector<Cell> vertex_cells() const;
  const std::vector<std::string>& rows() const { return rows_; }

  static void center(const Cell& c, double& x, double& y);
  Cell cell_at(double x, double y) const;  // nearest cell (may be a wall cell)

  // BFS distance (in cells, 4-connected) of every cell to `goal`, −1 where unreachable;
  // indexed i * width + j.
  std::vector<int> bfs_distances(const Cell& goal) const;

  // MJCF of the maze: wall boxes with contacts and a point mass on two slide joints.
  std::string mjcf(double point_radius) const;

 private:
  std::string name_;
  std::vector<std::string> rows_;
};

struct MazeSpec {
  std::string name;
  std::vector<std::string> rows;
  std::vector<std::pair<Cell, Cell>> tasks;  // (start, goal), tasks 1..5
};

const std::vector<MazeSpec>& reference_mazes();  // medium, large, giant

}  // namespace otql::pointmaze
