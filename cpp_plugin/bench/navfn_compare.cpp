// navfn, the global planner move_base ships with, on the maps of the
// planner core's `baseline1000` and `astar1000` benchmarks (the same
// generator, so the same cells), for a side-by-side figure:
//
//   make bench-navfn
//
// runs this and the core's benchmarks one after the other. Each line gives
// the median and the 90th percentile of repeated calls of what NavfnROS
// does per makePlan: copy the costmap in (setCostmap) and propagate the
// navigation function (Dijkstra, or navfn's A*), path extraction included.
// navfn plans for a point: the robot's size comes from the costmap's
// inflation, which costmap_2d maintains between calls and is not timed.

#include <navfn/navfn.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <vector>

namespace {

// The core's `random_blocks`: 5 × 5 blocks at xorshift positions until
// 1/per of the cells are blocked, two corners kept free.
std::vector<bool> random_blocks(int side, uint64_t seed, int per) {
  std::vector<bool> free(static_cast<size_t>(side) * side, true);
  uint64_t state = seed | 1;
  auto next = [&state] {
    state ^= state << 13;
    state ^= state >> 7;
    state ^= state << 17;
    return state;
  };
  const size_t target = static_cast<size_t>(side) * side / per;
  size_t blocked = 0;
  while (blocked < target) {
    const int x0 = static_cast<int>(next() % static_cast<uint64_t>(side - 5));
    const int y0 = static_cast<int>(next() % static_cast<uint64_t>(side - 5));
    for (int y = y0; y < y0 + 5; ++y)
      for (int x = x0; x < x0 + 5; ++x) {
        const size_t i = static_cast<size_t>(y) * side + x;
        if (free[i]) {
          free[i] = false;
          ++blocked;
        }
      }
  }
  free[0] = true;
  free[free.size() - 1] = true;
  return free;
}

// A ROS costmap: lethal (254) where a pose at the cell centre would touch
// an obstacle cell with a disc of `radius_cells`, free (0) elsewhere —
// the configuration space the core plans in, as costmap_2d's inflation
// with an inscribed radius of that size marks it.
std::vector<uint8_t> costmap(const std::vector<bool>& free, int side, double radius_cells) {
  std::vector<uint8_t> cost(free.size(), 0);
  const int reach = static_cast<int>(std::floor(radius_cells)) + 1;
  for (int y = 0; y < side; ++y)
    for (int x = 0; x < side; ++x) {
      if (free[static_cast<size_t>(y) * side + x]) continue;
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
void report(const char* name, int calls, F&& plan) {
  std::vector<double> ms;
  int found = 0;
  for (int k = 0; k < calls; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    found += plan() ? 1 : 0;
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                     .count());
  }
  std::sort(ms.begin(), ms.end());
  std::printf("%s: median %.2f ms, p90 %.2f ms, min %.2f ms (%d of %d calls found a path)\n",
              name, ms[ms.size() / 2], ms[ms.size() * 9 / 10], ms.front(), found, calls);
}

void compare(const char* map, std::vector<uint8_t> cost, int side) {
  navfn::NavFn nav(side, side);
  // NavfnROS plans from the goal back to the robot: the far corner to the
  // near one, one cell in (navfn walls the map's border).
  int start[2] = {side - 2, side - 2}, goal[2] = {1, 1};
  cost[static_cast<size_t>(side + 1)] = 0;
  cost[cost.size() - static_cast<size_t>(side) - 2] = 0;
  const auto run = [&](bool astar) {
    nav.setCostmap(cost.data(), true, true);
    nav.setStart(start);
    nav.setGoal(goal);
    return astar ? nav.calcNavFnAstar() : nav.calcNavFnDijkstra(true);
  };
  char name[128];
  std::snprintf(name, sizeof name, "navfn %s, Dijkstra", map);
  report(name, 20, [&] { return run(false); });
  std::snprintf(name, sizeof name, "navfn %s, A*", map);
  report(name, 20, [&] { return run(true); });
}

}  // namespace

int main() {
  const int side = 1000;
  // `astar1000`: blocks on 10 % of the cells, a point robot.
  const auto dense = random_blocks(side, 42, 10);
  compare("1000x1000, 10 % blocks, point robot", costmap(dense, side, 0.0), side);
  // `baseline1000`: blocks on 2 %, the Jackal's 0.34 m at 0.05 m cells.
  const auto sparse = random_blocks(side, 42, 50);
  compare("1000x1000, 2 % blocks, 0.34 m footprint inflated", costmap(sparse, side, 0.34 / 0.05),
          side);
  return 0;
}
