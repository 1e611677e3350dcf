#include "agent/mapping/grid2d.hpp"

#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>

namespace swarm::mapping {

GlobalGrid2D::GlobalGrid2D(const Eigen::Vector2d& min, const Eigen::Vector2d& max, double cell, double inflation)
    : min_(min), cell_(cell), inflation_(inflation) {
  if (!(cell > 0) || !(max.array() > min.array()).all()) throw std::invalid_argument("GlobalGrid2D: empty grid");
  nx_ = static_cast<int>(std::ceil((max.x() - min.x()) / cell));
  ny_ = static_cast<int>(std::ceil((max.y() - min.y()) / cell));
  cells_.assign(static_cast<std::size_t>(nx_) * ny_, Cell::kUnknown);
  inflated_.assign(cells_.size(), 0);
  // Cells whose nearest point lies within the radius of the occupied cell's centre... conservatively: every
  // cell whose centre is within inflation + half a cell diagonal's worth of the occupied cell's area.
  const int r = static_cast<int>(std::ceil(inflation / cell));
  for (int dx = -r; dx <= r; ++dx) {
    for (int dy = -r; dy <= r; ++dy) {
      // Distance between the two cells' closest points (0 for neighbours).
      const double gx = std::max(0, std::abs(dx) - 1) * cell, gy = std::max(0, std::abs(dy) - 1) * cell;
      if (std::hypot(gx, gy) < inflation || (dx == 0 && dy == 0)) disk_.emplace_back(dx, dy);
    }
  }
}

Eigen::Vector2i GlobalGrid2D::cellOf(const Eigen::Vector2d& p) const {
  return ((p - min_) / cell_).array().floor().cast<int>();
}

Eigen::Vector2d GlobalGrid2D::centerOf(const Eigen::Vector2i& c) const {
  return min_ + (c.cast<double>().array() + 0.5).matrix() * cell_;
}

void GlobalGrid2D::set(const Eigen::Vector2i& c, Cell value) {
  if (!inside(c)) return;
  Cell& old = cells_[index(c)];
  if (old == value) return;
  const int delta = (value == Cell::kOccupied) - (old == Cell::kOccupied);
  old = value;
  if (delta == 0) return;
  for (const Eigen::Vector2i& o : disk_) {
    const Eigen::Vector2i n = c + o;
    if (inside(n)) inflated_[index(n)] = static_cast<std::uint16_t>(inflated_[index(n)] + delta);
  }
}

bool GlobalGrid2D::segmentFree(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
  Eigen::Vector2i c = cellOf(a);
  const Eigen::Vector2i last = cellOf(b);
  if (blocked(c) || blocked(last)) return false;
  const Eigen::Vector2d d = b - a;
  Eigen::Vector2i step;
  Eigen::Vector2d t_max, t_delta;
  const Eigen::Vector2d ua = (a - min_) / cell_;
  for (int k = 0; k < 2; ++k) {
    if (d[k] > 0) {
      step[k] = 1;
      t_delta[k] = cell_ / d[k];
      t_max[k] = (c[k] + 1 - ua[k]) * cell_ / d[k];
    } else if (d[k] < 0) {
      step[k] = -1;
      t_delta[k] = -cell_ / d[k];
      t_max[k] = (c[k] - ua[k]) * cell_ / d[k];
    } else {
      step[k] = 0;
      t_delta[k] = t_max[k] = std::numeric_limits<double>::infinity();
    }
  }
  const int max_steps = std::abs(last.x() - c.x()) + std::abs(last.y() - c.y()) + 2;
  for (int i = 0; i < max_steps && c != last; ++i) {
    const int k = t_max[0] < t_max[1] ? 0 : 1;
    c[k] += step[k];
    t_max[k] += t_delta[k];
    if (blocked(c)) return false;
  }
  return true;
}

int GlobalGrid2D::count(Cell value) const {
  int n = 0;
  for (Cell c : cells_) n += c == value;
  return n;
}

std::size_t GlobalGrid2D::memoryBytes() const {
  return cells_.capacity() * sizeof(Cell) + inflated_.capacity() * sizeof(std::uint16_t) +
         disk_.capacity() * sizeof(Eigen::Vector2i) + sizeof(*this);
}

void GlobalGrid2D::writePng(const std::string& path, const std::vector<Mark>& marks) const {
  const int k = std::max(1, (800 + nx_ - 1) / nx_);  // pixels per cell: about 800 px wide
  const int w = nx_ * k, h = ny_ * k;
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(w) * h * 3);
  auto put = [&](int x, int y, std::uint32_t colour) {
    if (x < 0 || y < 0 || x >= nx_ || y >= ny_) return;
    for (int py = 0; py < k; ++py) {
      for (int px = 0; px < k; ++px) {
        const std::size_t i = (static_cast<std::size_t>((ny_ - 1 - y) * k + py) * w + x * k + px) * 3;  // north up
        rgb[i] = static_cast<std::uint8_t>(colour >> 16);
        rgb[i + 1] = static_cast<std::uint8_t>(colour >> 8);
        rgb[i + 2] = static_cast<std::uint8_t>(colour);
      }
    }
  };
  for (int y = 0; y < ny_; ++y) {
    for (int x = 0; x < nx_; ++x) {
      const Eigen::Vector2i c(x, y);
      const Cell v = cells_[index(c)];
      std::uint32_t colour = v == Cell::kUnknown ? 0xb4b4b4 : 0xffffff;
      if (inflated_[index(c)] > 0) colour = 0x505050;
      if (v == Cell::kOccupied) colour = 0x000000;
      put(x, y, colour);
    }
  }
  for (const Mark& m : marks) {
    const Eigen::Vector2i c = cellOf(m.p);
    put(c.x(), c.y(), m.rgb);
  }
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "wb"), &std::fclose);
  if (!file) throw std::runtime_error(path + ": cannot open for writing");
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (png == nullptr || info == nullptr) {
    png_destroy_write_struct(&png, &info);
    throw std::runtime_error(path + ": libpng could not start");
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw std::runtime_error(path + ": libpng failed to write");
  }
  png_init_io(png, file.get());
  png_set_IHDR(png, info, static_cast<png_uint_32>(w), static_cast<png_uint_32>(h), 8, PNG_COLOR_TYPE_RGB,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < h; ++y) png_write_row(png, &rgb[static_cast<std::size_t>(y) * w * 3]);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
}

}  // namespace swarm::mapping
