// Thin C wrapper over octomap::OcTree. No planning logic: conversions,
// exception barriers and the capture of OctoMap's diagnostics.

// No debug output from OctoMap's templates (it would print progress lines
// such as "Writing N nodes to output stream" on the user's terminal).
#ifndef OCTOMAP_NODEBUGOUT
#define OCTOMAP_NODEBUGOUT
#endif
#include <octomap/octomap_types.h>

#include <sstream>
#include <string>

// OctoMap reports problems by printing to stderr from header templates that
// are instantiated in this translation unit. Capture them per thread so that
// they reach the caller as an error message instead of the user's terminal.
namespace nbv_capture {
thread_local std::string chatter;
}
#undef OCTOMAP_WARNING
#undef OCTOMAP_WARNING_STR
#undef OCTOMAP_ERROR
#undef OCTOMAP_ERROR_STR
#define NBV_CAPTURE_PRINTF(prefix, ...)                          \
  do {                                                           \
    char nbv_buf_[512];                                          \
    snprintf(nbv_buf_, sizeof nbv_buf_, __VA_ARGS__);            \
    nbv_capture::chatter += prefix;                              \
    nbv_capture::chatter += nbv_buf_;                            \
  } while (0)
#define OCTOMAP_WARNING(...) NBV_CAPTURE_PRINTF("octomap warning: ", __VA_ARGS__)
#define OCTOMAP_ERROR(...) NBV_CAPTURE_PRINTF("octomap error: ", __VA_ARGS__)
#define OCTOMAP_WARNING_STR(args)                                   \
  do {                                                              \
    std::ostringstream nbv_os_;                                     \
    nbv_os_ << "octomap warning: " << args << "\n";                 \
    nbv_capture::chatter += nbv_os_.str();                          \
  } while (0)
#define OCTOMAP_ERROR_STR(args)                                     \
  do {                                                              \
    std::ostringstream nbv_os_;                                     \
    nbv_os_ << "octomap error: " << args << "\n";                   \
    nbv_capture::chatter += nbv_os_.str();                          \
  } while (0)

#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <vector>

#include "nbv_octomap.h"

struct nbv_octree {
  explicit nbv_octree(double res) : tree(res) {}
  octomap::OcTree tree;
  std::vector<uint16_t> free_keys, occupied_keys;
  std::string buffer;
  octomap::KeySet free_set, occupied_set;
};

namespace {

thread_local std::string last_error;

void set_error(const std::string& what) {
  last_error = what;
  if (!nbv_capture::chatter.empty()) {
    last_error += " (" + nbv_capture::chatter + ")";
  }
}

// Runs `f`, turning exceptions into NBV_ERROR with a message.
template <class F>
int guarded(const char* name, F&& f) {
  nbv_capture::chatter.clear();
  last_error.clear();
  try {
    int rc = f();
    if (rc == NBV_ERROR && last_error.empty()) set_error(name);
    return rc;
  } catch (const std::exception& e) {
    set_error(std::string(name) + ": " + e.what());
  } catch (...) {
    set_error(std::string(name) + ": unknown C++ exception");
  }
  return NBV_ERROR;
}

int fail(const std::string& what) {
  set_error(what);
  return NBV_ERROR;
}

octomap::OcTreeKey to_key(const uint16_t* k) { return octomap::OcTreeKey(k[0], k[1], k[2]); }

void flatten(const octomap::KeySet& set, std::vector<uint16_t>& out) {
  out.clear();
  out.reserve(set.size() * 3);
  for (const auto& k : set) {
    out.push_back(k[0]);
    out.push_back(k[1]);
    out.push_back(k[2]);
  }
}

template <class It>
size_t collect(It it, It end, nbv_leaf* out, size_t capacity) {
  size_t n = 0;
  for (; it != end; ++it, ++n) {
    if (n < capacity) {
      out[n].x = it.getX();
      out[n].y = it.getY();
      out[n].z = it.getZ();
      out[n].size = it.getSize();
      out[n].log_odds = it->getLogOdds();
    }
  }
  return n;
}

// The box of nbv_octree_column_max, in keys (half-open in x and y).
struct ColumnBox {
  unsigned x0, x1, y0, y1, z0, z1;
  size_t width;
  float* out;
};

bool outside(unsigned bx, unsigned by, unsigned bz, unsigned size, const ColumnBox& box) {
  return bx >= box.x1 || bx + size <= box.x0 || by >= box.y1 || by + size <= box.y0 ||
         bz > box.z1 || bz + size <= box.z0;
}

// A leaf covering keys [bx, bx + size)² in x and y (inside the box in z).
inline void column_leaf(float l, unsigned bx, unsigned by, unsigned size, const ColumnBox& box) {
  if (size == 1) {  // most leaves of a fine map: one voxel, inside the box
    float& c = box.out[(by - box.y0) * box.width + (bx - box.x0)];
    if (l > c) c = l;
    return;
  }
  const unsigned x0 = std::max(bx, box.x0), x1 = std::min(bx + size, box.x1);
  const unsigned y0 = std::max(by, box.y0), y1 = std::min(by + size, box.y1);
  for (unsigned y = y0; y < y1; ++y) {
    float* row = box.out + (y - box.y0) * box.width;
    for (unsigned x = x0; x < x1; ++x) {
      float& c = row[x - box.x0];
      if (l > c) c = l;
    }
  }
}

// Visits the inner node covering keys [bx, bx + size)³ from (bx, by, bz);
// children follow OctoMap's index order (bit 0: x, bit 1: y, bit 2: z).
// Leaf children are handled here rather than by a call each: most leaves
// of a fine map are single voxels, and the calls were a third of the walk.
void column_max(const octomap::OcTree& tree, const octomap::OcTreeNode* node, unsigned bx,
                unsigned by, unsigned bz, unsigned size, const ColumnBox& box) {
  const unsigned half = size / 2;
  for (unsigned i = 0; i < 8; ++i) {
    if (!tree.nodeChildExists(node, i)) continue;
    const unsigned cx = bx + (i & 1 ? half : 0), cy = by + (i & 2 ? half : 0),
                   cz = bz + (i & 4 ? half : 0);
    if (outside(cx, cy, cz, half, box)) continue;
    const octomap::OcTreeNode* child = tree.getNodeChild(node, i);
    if (tree.nodeHasChildren(child))
      column_max(tree, child, cx, cy, cz, half, box);
    else
      column_leaf(child->getLogOdds(), cx, cy, half, box);
  }
}

// updateNode(key, update, lazy = true) for each key, as OctoMap does it —
// the early-abort search, then updateNodeRecurs creating or expanding nodes
// on the way down — with one descent per key instead of two, each started
// where the previous key's path parts from this one's: the keys of a scan
// come ray by ray, and neighbours share all but the last levels of their
// paths. The same tests in the same order meet the same nodes, so the same
// nodes are created or expanded and every value is OctoMap's. Nothing is
// pruned in lazy mode, so the nodes of a kept path stay valid.
void update_keys_lazy(octomap::OcTree& tree, const uint16_t* keys, size_t n, float update) {
  const unsigned bottom = tree.getTreeDepth();
  const float cmin = tree.getClampingThresMinLog(), cmax = tree.getClampingThresMaxLog();
  std::vector<octomap::OcTreeNode*> path(bottom + 1);
  octomap::OcTreeKey prev;
  bool have_path = false;
  unsigned valid = 0;  // path[0..valid] lead to prev
  for (size_t i = 0; i < n; ++i) {
    const octomap::OcTreeKey key = to_key(keys + 3 * i);
    if (tree.getRoot() == nullptr) {  // the first node: OctoMap's own path
      tree.updateNode(key, update, true);
      have_path = false;
      continue;
    }
    path[0] = tree.getRoot();
    unsigned depth = 0;
    if (have_path) {
      // The node at depth d is fixed by each coordinate's top d bits.
      const unsigned diff = (key[0] ^ prev[0]) | (key[1] ^ prev[1]) | (key[2] ^ prev[2]);
      const unsigned shared = diff == 0 ? bottom : static_cast<unsigned>(__builtin_clz(diff)) - (32 - bottom);
      depth = std::min(shared, valid);
    }
    // search(key), from the shared node down.
    octomap::OcTreeNode* node = path[depth];
    octomap::OcTreeNode* leaf = nullptr;
    while (true) {
      if (depth == bottom) {
        leaf = node;
        break;
      }
      const unsigned pos = octomap::computeChildIdx(key, bottom - 1 - depth);
      if (!tree.nodeChildExists(node, pos)) {
        if (!tree.nodeHasChildren(node)) leaf = node;  // a pruned leaf
        break;
      }
      node = tree.getNodeChild(node, pos);
      path[++depth] = node;
    }
    prev = key;
    have_path = true;
    valid = depth;
    // The early abort: no change at a clamping threshold.
    if (leaf && ((update >= 0 && leaf->getLogOdds() >= cmax) || (update <= 0 && leaf->getLogOdds() <= cmin)))
      continue;
    // updateNodeRecurs from where the search stopped: every node above it
    // existed, so none of them was created or expanded on the way down.
    bool just_created = false;
    while (depth < bottom) {
      const unsigned pos = octomap::computeChildIdx(key, bottom - 1 - depth);
      bool created = false;
      if (!tree.nodeChildExists(node, pos)) {
        if (!tree.nodeHasChildren(node) && !just_created) {
          tree.expandNode(node);
        } else {
          tree.createNodeChild(node, pos);
          created = true;
        }
      }
      node = tree.getNodeChild(node, pos);
      path[++depth] = node;
      just_created = created;
    }
    tree.updateNodeLogOdds(node, update);
    valid = bottom;
  }
}

}  // namespace

extern "C" {

int nbv_octree_column_max(const nbv_octree* t, uint16_t kx0, uint16_t ky0, size_t width,
                          size_t height, uint16_t kz0, uint16_t kz1, float* out) {
  return guarded("column_max", [&] {
    if (kx0 + width > 65536 || ky0 + height > 65536 || kz0 > kz1)
      return fail("column box outside the key range");
    const ColumnBox box{kx0,  static_cast<unsigned>(kx0 + width),
                        ky0,  static_cast<unsigned>(ky0 + height),
                        kz0,  kz1,
                        width, out};
    const octomap::OcTreeNode* root = t->tree.getRoot();
    if (root == nullptr || outside(0, 0, 0, 65536, box)) return NBV_OK;
    if (t->tree.nodeHasChildren(root))
      column_max(t->tree, root, 0, 0, 0, 65536, box);
    else
      column_leaf(root->getLogOdds(), 0, 0, 65536, box);
    return NBV_OK;
  });
}

const char* nbv_octomap_last_error(void) { return last_error.c_str(); }

nbv_octree* nbv_octree_new(double resolution) {
  last_error.clear();
  if (!(resolution > 0.0) || !std::isfinite(resolution)) {
    set_error("resolution must be a positive number");
    return nullptr;
  }
  try {
    return new nbv_octree(resolution);
  } catch (const std::exception& e) {
    set_error(std::string("nbv_octree_new: ") + e.what());
  } catch (...) {
    set_error("nbv_octree_new: unknown C++ exception");
  }
  return nullptr;
}

void nbv_octree_free(nbv_octree* tree) { delete tree; }

int nbv_octree_set_params(nbv_octree* t, double hit, double miss, double cmin, double cmax, double occ) {
  return guarded("set_params", [&] {
    t->tree.setProbHit(hit);
    t->tree.setProbMiss(miss);
    t->tree.setClampingThresMin(cmin);
    t->tree.setClampingThresMax(cmax);
    t->tree.setOccupancyThres(occ);
    return NBV_OK;
  });
}

int nbv_octree_get_params(const nbv_octree* t, double* hit, double* miss, double* cmin, double* cmax, double* occ) {
  return guarded("get_params", [&] {
    *hit = t->tree.getProbHit();
    *miss = t->tree.getProbMiss();
    *cmin = t->tree.getClampingThresMin();
    *cmax = t->tree.getClampingThresMax();
    *occ = t->tree.getOccupancyThres();
    return NBV_OK;
  });
}

double nbv_octree_resolution(const nbv_octree* t) { return t->tree.getResolution(); }
size_t nbv_octree_size(const nbv_octree* t) { return t->tree.size(); }
size_t nbv_octree_leaf_count(const nbv_octree* t) { return t->tree.getNumLeafNodes(); }

int nbv_octree_bounds(const nbv_octree* t, double* min3, double* max3) {
  return guarded("bounds", [&] {
    double x, y, z;
    t->tree.getMetricMin(x, y, z);
    min3[0] = x; min3[1] = y; min3[2] = z;
    t->tree.getMetricMax(x, y, z);
    max3[0] = x; max3[1] = y; max3[2] = z;
    return NBV_OK;
  });
}

int nbv_octree_coord_to_key(const nbv_octree* t, double x, double y, double z, uint16_t* k) {
  return guarded("coord_to_key", [&] {
    octomap::OcTreeKey key;
    if (!t->tree.coordToKeyChecked(octomap::point3d(x, y, z), key)) return fail("point out of the tree's range");
    k[0] = key[0]; k[1] = key[1]; k[2] = key[2];
    return NBV_OK;
  });
}

int nbv_octree_key_to_coord(const nbv_octree* t, const uint16_t* k, double* xyz) {
  return guarded("key_to_coord", [&] {
    octomap::point3d p = t->tree.keyToCoord(to_key(k));
    xyz[0] = p.x(); xyz[1] = p.y(); xyz[2] = p.z();
    return NBV_OK;
  });
}

int nbv_octree_search_key(const nbv_octree* t, const uint16_t* k, float* l) {
  return guarded("search_key", [&] {
    const octomap::OcTreeNode* n = t->tree.search(to_key(k));
    if (!n) return 0;
    *l = n->getLogOdds();
    return 1;
  });
}

int nbv_octree_search(const nbv_octree* t, double x, double y, double z, float* l) {
  return guarded("search", [&] {
    octomap::OcTreeKey key;
    if (!t->tree.coordToKeyChecked(octomap::point3d(x, y, z), key)) return fail("point out of the tree's range");
    const octomap::OcTreeNode* n = t->tree.search(key);
    if (!n) return 0;
    *l = n->getLogOdds();
    return 1;
  });
}

int nbv_octree_compute_update(nbv_octree* t, const double* o, const float* xyz, size_t n, double max_range,
                              const uint16_t** free_keys, size_t* n_free, const uint16_t** occ_keys,
                              size_t* n_occ) {
  return guarded("compute_update", [&] {
    octomap::Pointcloud cloud;
    cloud.reserve(n);
    for (size_t i = 0; i < n; ++i) cloud.push_back(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    t->free_set.clear();
    t->occupied_set.clear();
    t->tree.computeUpdate(cloud, octomap::point3d(o[0], o[1], o[2]), t->free_set, t->occupied_set, max_range);
    flatten(t->free_set, t->free_keys);
    flatten(t->occupied_set, t->occupied_keys);
    *free_keys = t->free_keys.data();
    *n_free = t->free_set.size();
    *occ_keys = t->occupied_keys.data();
    *n_occ = t->occupied_set.size();
    return NBV_OK;
  });
}

int nbv_octree_update_keys(nbv_octree* t, const uint16_t* keys, size_t n, int occupied, int lazy) {
  return guarded("update_keys", [&] {
    if (lazy && !t->tree.isChangeDetectionEnabled()) {
      update_keys_lazy(t->tree, keys, n, occupied ? t->tree.getProbHitLog() : t->tree.getProbMissLog());
    } else {
      for (size_t i = 0; i < n; ++i) t->tree.updateNode(to_key(keys + 3 * i), occupied != 0, lazy != 0);
    }
    return NBV_OK;
  });
}

int nbv_octree_update_inner(nbv_octree* t) {
  return guarded("update_inner", [&] {
    t->tree.updateInnerOccupancy();
    return NBV_OK;
  });
}

int nbv_octree_set_keys(nbv_octree* t, const uint16_t* keys, const float* l, size_t n) {
  return guarded("set_keys", [&] {
    for (size_t i = 0; i < n; ++i) t->tree.setNodeValue(to_key(keys + 3 * i), l[i]);
    return NBV_OK;
  });
}

int nbv_octree_cast_ray(const nbv_octree* t, const double* o, const double* d, int ignore_unknown,
                        double max_range, double* end) {
  return guarded("cast_ray", [&] {
    octomap::point3d dir(d[0], d[1], d[2]);
    if (dir.norm() == 0.0) return fail("ray direction is zero");
    octomap::point3d hit;
    bool found = t->tree.castRay(octomap::point3d(o[0], o[1], o[2]), dir, hit, ignore_unknown != 0, max_range);
    if (!nbv_capture::chatter.empty()) return fail("cast_ray");
    end[0] = hit.x(); end[1] = hit.y(); end[2] = hit.z();
    return found ? 1 : 0;
  });
}

size_t nbv_octree_leaves_bbx(const nbv_octree* t, const double* lo, const double* hi, nbv_leaf* out,
                             size_t capacity) {
  size_t count = 0;
  int rc = guarded("leaves_bbx", [&] {
    octomap::OcTreeKey kmin, kmax;
    if (!t->tree.coordToKeyChecked(octomap::point3d(lo[0], lo[1], lo[2]), kmin) ||
        !t->tree.coordToKeyChecked(octomap::point3d(hi[0], hi[1], hi[2]), kmax))
      return fail("box out of the tree's range");
    count = collect(t->tree.begin_leafs_bbx(kmin, kmax), t->tree.end_leafs_bbx(), out, capacity);
    return NBV_OK;
  });
  return rc == NBV_OK ? count : static_cast<size_t>(-1);
}

size_t nbv_octree_leaves(const nbv_octree* t, nbv_leaf* out, size_t capacity) {
  size_t count = 0;
  int rc = guarded("leaves", [&] {
    count = collect(t->tree.begin_leafs(), t->tree.end_leafs(), out, capacity);
    return NBV_OK;
  });
  return rc == NBV_OK ? count : static_cast<size_t>(-1);
}

int nbv_octree_write(nbv_octree* t, int kind, const uint8_t** bytes, size_t* len) {
  return guarded("write", [&] {
    std::ostringstream os(std::ios::binary);
    switch (kind) {
      case 0: t->tree.writeData(os); break;
      case 1: t->tree.write(os); break;
      case 2:
        // writeBinaryConst's header, written here: the library's own copy
        // prints progress lines to stderr.
        os << "# Octomap OcTree binary file\n";
        os << "id " << t->tree.getTreeType() << "\n";
        os << "size " << t->tree.size() << "\n";
        os << "res " << t->tree.getResolution() << "\n";
        os << "data\n";
        t->tree.writeBinaryData(os);
        break;
      default: return fail("unknown serialisation kind");
    }
    if (!os) return fail("serialisation failed");
    t->buffer = os.str();
    *bytes = reinterpret_cast<const uint8_t*>(t->buffer.data());
    *len = t->buffer.size();
    return NBV_OK;
  });
}

nbv_octree* nbv_octree_read_full_data(double resolution, const uint8_t* bytes, size_t len) {
  nbv_octree* t = nbv_octree_new(resolution);
  if (!t) return nullptr;
  int rc = guarded("read_full_data", [&] {
    std::istringstream is(std::string(reinterpret_cast<const char*>(bytes), len), std::ios::binary);
    t->tree.readData(is);
    if (!is && !is.eof()) return fail("the data stream failed while reading");
    if (!nbv_capture::chatter.empty()) return fail("reading the data");
    return NBV_OK;
  });
  if (rc != NBV_OK) {
    delete t;
    return nullptr;
  }
  return t;
}

}  // extern "C"
