#pragma once
// 2-D polyline geometry for the front end's priority rules (paper section 4.1): the part of a path inside the
// circle of radius r_thr around a vehicle, and whether two such parts cross. "Crossing" is geometric, time is
// not part of it (docs/algorithm-notes.md): the segments intersect, or come closer than a clearance.

#include <Eigen/Core>

#include <vector>

namespace swarm::front_end {

using Path2D = std::vector<Eigen::Vector2d>;

struct Segment {
  Eigen::Vector2d a, b;
};

double pathLength(const Path2D& path);

// The part of `path` still ahead of a vehicle at `position`: from the path's closest point to it on. What is
// behind a vehicle cannot conflict with anyone any more, so the priority rules compare paths ahead.
Path2D aheadOf(const Path2D& path, const Eigen::Vector2d& position);

// The pieces of `path` inside the circle (centre, radius), each segment clipped to it.
std::vector<Segment> clipToCircle(const Path2D& path, const Eigen::Vector2d& centre, double radius);

// The parts of segment s outside the circle (centre, radius): none, one or two pieces.
std::vector<Segment> outsideCircle(const Segment& s, const Eigen::Vector2d& centre, double radius);
// The pieces of `path` inside the circle of radius r_out and outside the one of radius r_in (same centre).
std::vector<Segment> clipToAnnulus(const Path2D& path, const Eigen::Vector2d& centre, double r_in, double r_out);

// Smallest distance between two segments (0 when they intersect).
double segmentDistance(const Segment& s, const Segment& t);

// True when some segment of `a` and some segment of `b` are closer than `clearance` (or intersect).
bool crosses(const std::vector<Segment>& a, const std::vector<Segment>& b, double clearance);
bool crosses(const Segment& s, const std::vector<Segment>& b, double clearance);

}  // namespace swarm::front_end
