// The lethal cells of a move_base costmap as points for
// nbv_planner_set_obstacles(): with `use_costmap_obstacles`, obstacles that
// only the costmap knows (a laser's, a bumper's) count as obstacle cells of
// the planning grid. Only built where costmap_2d is available.
#ifndef NBV_PLANNER_COSTMAP_OBSTACLES_H
#define NBV_PLANNER_COSTMAP_OBSTACLES_H

#include <costmap_2d/cost_values.h>
#include <costmap_2d/costmap_2d.h>
#include <nbv_planner/nbv_planner_ffi.h>

#include <vector>

namespace nbv_planner {

// Centres of the cells whose cost is LETHAL_OBSTACLE, in the costmap's frame.
// The caller holds the costmap's lock (move_base does during makePlan).
inline std::vector<NbvPoint> lethalCells(const costmap_2d::Costmap2D& costmap) {
  std::vector<NbvPoint> out;
  const unsigned char* cost = costmap.getCharMap();
  const unsigned int nx = costmap.getSizeInCellsX(), ny = costmap.getSizeInCellsY();
  for (unsigned int my = 0; my < ny; ++my) {
    for (unsigned int mx = 0; mx < nx; ++mx) {
      if (cost[my * nx + mx] != costmap_2d::LETHAL_OBSTACLE) continue;
      NbvPoint p{};
      costmap.mapToWorld(mx, my, p.x, p.y);
      out.push_back(p);
    }
  }
  return out;
}

}  // namespace nbv_planner

#endif  // NBV_PLANNER_COSTMAP_OBSTACLES_H
