#pragma once
// The 2-D global grid for the front end (paper section 3.1): occupied voxels of the flight height band,
// projected onto the ground plane, over the scenario's bounds (known to every agent; the obstacles are not).
// It is kept and grows as the vehicle flies: cells outside the rolling buffer keep what was last seen there.
// Each cell is unknown, free or occupied; a separate count layer holds the inflation (vehicle radius plus a
// margin), maintained incrementally whenever a cell changes, so that a query is one lookup.

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace swarm::mapping {

enum class Cell : std::uint8_t { kUnknown = 0, kFree = 1, kOccupied = 2 };

class GlobalGrid2D {
 public:
  // The grid covers [min, max] with square cells of `cell` metres; `inflation` is the radius around an
  // occupied cell's centre within which other cells count as blocked [m].
  GlobalGrid2D(const Eigen::Vector2d& min, const Eigen::Vector2d& max, double cell, double inflation);

  int width() const { return nx_; }
  int height() const { return ny_; }
  double cellSize() const { return cell_; }
  double inflation() const { return inflation_; }
  Eigen::Vector2d origin() const { return min_; }
  bool inside(const Eigen::Vector2i& c) const { return c.x() >= 0 && c.y() >= 0 && c.x() < nx_ && c.y() < ny_; }
  bool inside(const Eigen::Vector2d& p) const { return inside(cellOf(p)); }
  Eigen::Vector2i cellOf(const Eigen::Vector2d& p) const;
  Eigen::Vector2d centerOf(const Eigen::Vector2i& c) const;

  Cell cell(const Eigen::Vector2i& c) const { return inside(c) ? cells_[index(c)] : Cell::kUnknown; }
  void set(const Eigen::Vector2i& c, Cell value);
  // Occupied or within the inflation of an occupied cell. Outside the grid counts as blocked.
  bool blocked(const Eigen::Vector2i& c) const { return !inside(c) || inflated_[index(c)] > 0; }
  // Not blocked; unknown space counts as free (the front end's reading).
  bool pointFree(const Eigen::Vector2d& p) const { return !blocked(cellOf(p)); }
  // No blocked cell along the segment (every cell the segment passes through, exactly).
  bool segmentFree(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const;

  int count(Cell value) const;
  std::size_t memoryBytes() const;
  // Writes the grid as an 8-bit RGB PNG (north up, square pixels per cell, about 800 px wide): unknown grey, free white, occupied black, inflation
  // dark grey; `marks` are drawn as coloured dots (x, y, rgb), for starts, goals and the path.
  struct Mark {
    Eigen::Vector2d p;
    std::uint32_t rgb;
  };
  void writePng(const std::string& path, const std::vector<Mark>& marks = {}) const;

 private:
  std::size_t index(const Eigen::Vector2i& c) const { return static_cast<std::size_t>(c.y()) * nx_ + c.x(); }

  Eigen::Vector2d min_;
  double cell_;
  double inflation_;
  int nx_, ny_;
  std::vector<Cell> cells_;
  std::vector<std::uint16_t> inflated_;      // occupied cells within `inflation` of this one
  std::vector<Eigen::Vector2i> disk_;        // offsets within the inflation radius
};

}  // namespace swarm::mapping
