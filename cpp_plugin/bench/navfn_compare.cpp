// navfn, the global planner move_base ships with, on the benchmark map
// families that `nbv families` writes (map_server PGMs, so both sides plan
// on the same cells), for a side-by-side figure:
//
//   make bench-navfn
//
// runs `nbv families`, this, and `nbv bench-families`, which prints the
// ratios. Each line gives the median of repeated calls of what NavfnROS does
// per makePlan: copy the costmap in (setCostmap), propagate the navigation
// function (Dijkstra, or navfn's A*) and extract the path. navfn plans for
// a point: the robot's size comes from the costmap's inflation, which
// costmap_2d maintains between calls and is not timed.
//
//   navfn_compare DIR [CALLS [NAME]]
//
// NAME times that family only (`nbv bench-families --navfn-bin` runs it
// on each family just before timing the planner on the same one).

#include <navfn/navfn.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

// A map_server trinary PGM as `nbv families` writes it (P5, 0 occupied,
// 205 unknown, anything else free, the top row first), as rows from the
// bottom: 1 free, 0 occupied, -1 unknown.
std::vector<int8_t> read_pgm(const std::string& path, int* side) {
  std::ifstream in(path, std::ios::binary);
  std::string magic;
  int w = 0, h = 0, max = 0;
  in >> magic >> w >> h >> max;
  in.get();
  if (!in || magic != "P5" || w != h || max != 255) {
    std::fprintf(stderr, "%s: not a square 8-bit PGM\n", path.c_str());
    std::exit(2);
  }
  std::vector<unsigned char> raw(static_cast<size_t>(w) * h);
  in.read(reinterpret_cast<char*>(raw.data()), static_cast<std::streamsize>(raw.size()));
  if (!in) {
    std::fprintf(stderr, "%s: truncated\n", path.c_str());
    std::exit(2);
  }
  std::vector<int8_t> cells(raw.size());
  for (int r = 0; r < h; ++r)
    for (int x = 0; x < w; ++x) {
      const unsigned char v = raw[static_cast<size_t>(r) * w + x];
      cells[static_cast<size_t>(h - 1 - r) * w + x] = v == 0 ? 0 : (v == 205 ? -1 : 1);
    }
  *side = w;
  return cells;
}

// A ROS costmap: lethal (254) where a pose at the cell centre would touch
// an obstacle cell with a disc of `radius_cells`, unknown (255) on unknown
// cells, free (0) elsewhere — the configuration space the core plans in,
// as costmap_2d's inflation with an inscribed radius of that size marks it.
std::vector<uint8_t> costmap(const std::vector<int8_t>& cells, int side, double radius_cells) {
  std::vector<uint8_t> cost(cells.size(), 0);
  for (size_t i = 0; i < cells.size(); ++i)
    if (cells[i] < 0) cost[i] = 255;
  const int reach = static_cast<int>(std::floor(radius_cells)) + 1;
  for (int y = 0; y < side; ++y)
    for (int x = 0; x < side; ++x) {
      if (cells[static_cast<size_t>(y) * side + x] != 0) continue;
      for (int dy = -reach; dy <= reach; ++dy)
        for (int dx = -reach; dx <= reach; ++dx) {
          // The disc touches the obstacle's square: nearest-point distance.
          const double gx = std::max(0.0, std::abs(dx) - 0.5), gy = std::max(0.0, std::abs(dy) - 0.5);
          const int cx = x + dx, cy = y + dy;
          if (gx * gx + gy * gy <= radius_cells * radius_cells + 1e-9 && cx >= 0 && cy >= 0 &&
              cx < side && cy < side)
            cost[static_cast<size_t>(cy) * side + cx] = 254;
        }
    }
  return cost;
}

template <class F>
double median_ms(int calls, F&& plan, bool* found) {
  std::vector<double> ms;
  *found = true;
  for (int k = 0; k < calls; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    *found = plan() && *found;
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                     .count());
  }
  std::sort(ms.begin(), ms.end());
  return ms[ms.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: navfn_compare DIR [CALLS [NAME]]\n");
    return 2;
  }
  const std::string dir = argv[1];
  const int calls = argc > 2 ? std::max(1, std::atoi(argv[2])) : 11;
  const std::string only = argc > 3 ? argv[3] : "";
  bool any = false;
  std::ifstream tsv(dir + "/families.tsv");
  std::string line;
  std::getline(tsv, line);  // the header
  while (std::getline(tsv, line)) {
    std::istringstream f(line);
    std::string name;
    int start[2], goal[2];
    double radius_cells = 0.0;
    if (!(f >> name >> start[0] >> start[1] >> goal[0] >> goal[1] >> radius_cells)) continue;
    if (!only.empty() && name != only) continue;
    any = true;
    int side = 0;
    // The updated map: navfn has no state to carry from the map before, so
    // every call on it is a first call.
    const auto cells = read_pgm(dir + "/" + name + "_updated.pgm", &side);
    const auto cost = costmap(cells, side, radius_cells);
    navfn::NavFn nav(side, side);
    // NavfnROS plans from the goal back to the robot.
    const auto run = [&](bool astar) {
      nav.setCostmap(cost.data(), true, true);
      nav.setStart(goal);
      nav.setGoal(start);
      return astar ? nav.calcNavFnAstar() : nav.calcNavFnDijkstra(true);
    };
    bool found = false;
    const double a = median_ms(calls, [&] { return run(true); }, &found);
    std::printf("navfn %s astar %.3f %s\n", name.c_str(), a, found ? "found" : "none");
    const double d = median_ms(calls, [&] { return run(false); }, &found);
    std::printf("navfn %s dijkstra %.3f %s\n", name.c_str(), d, found ? "found" : "none");
  }
  if (!any) {
    std::fprintf(stderr, "%s/families.tsv: no family %s\n", dir.c_str(),
                 only.empty() ? "at all" : only.c_str());
    return 1;
  }
  return 0;
}
