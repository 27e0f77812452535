/*
 * A thin C interface over OctoMap's OcTree (liboctomap 1.9), for bindgen.
 *
 * Every function catches C++ exceptions and reports failure through its
 * return value; the reason is then available from nbv_octomap_last_error()
 * (per thread). OctoMap's own warnings and errors are captured into that
 * message instead of being printed.
 *
 * Keys are OctoMap's OcTreeKey: three uint16_t per voxel.
 * Log-odds are OctoMap's float values; probability = 1 / (1 + exp(-l)).
 */
#ifndef NBV_OCTOMAP_H
#define NBV_OCTOMAP_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct nbv_octree nbv_octree;

/* A leaf as returned by nbv_octree_leaves_bbx: centre, side length, log-odds. */
typedef struct nbv_leaf {
  double x, y, z;
  double size;
  float log_odds;
} nbv_leaf;

/* Status codes. */
#define NBV_OK 0
#define NBV_ERROR (-1)

/* The message of the last failure on this thread ("" if none). */
const char* nbv_octomap_last_error(void);

/* A new empty tree; NULL on failure. */
nbv_octree* nbv_octree_new(double resolution);
void nbv_octree_free(nbv_octree* tree);

/* Sensor model and thresholds (probabilities). */
int nbv_octree_set_params(nbv_octree* tree, double prob_hit, double prob_miss,
                          double clamp_min, double clamp_max, double occupancy_threshold);
int nbv_octree_get_params(const nbv_octree* tree, double* prob_hit, double* prob_miss,
                          double* clamp_min, double* clamp_max, double* occupancy_threshold);

double nbv_octree_resolution(const nbv_octree* tree);
size_t nbv_octree_size(const nbv_octree* tree);
size_t nbv_octree_leaf_count(const nbv_octree* tree);
/* Metric bounding box of the known space; zeros for an empty tree. */
int nbv_octree_bounds(const nbv_octree* tree, double* min3, double* max3);

/* Key of a coordinate; NBV_ERROR when the point is out of the tree's range. */
int nbv_octree_coord_to_key(const nbv_octree* tree, double x, double y, double z, uint16_t* key3);
/* Centre of the voxel of a key. */
int nbv_octree_key_to_coord(const nbv_octree* tree, const uint16_t* key3, double* xyz3);

/* Log-odds of the voxel at a key or point: 1 found, 0 unknown, NBV_ERROR. */
int nbv_octree_search_key(const nbv_octree* tree, const uint16_t* key3, float* log_odds);
int nbv_octree_search(const nbv_octree* tree, double x, double y, double z, float* log_odds);

/*
 * The voxels one scan affects, as OctoMap's insertPointCloud computes them
 * (computeUpdate): free voxels along each ray, occupied voxels at the end
 * points; rays longer than max_range (< 0: unlimited) clear space up to
 * max_range and mark nothing. The keys stay valid in the tree's scratch
 * buffers until the next call on the tree.
 */
int nbv_octree_compute_update(nbv_octree* tree, const double* origin3, const float* xyz, size_t n_points,
                              double max_range, const uint16_t** free_keys, size_t* n_free,
                              const uint16_t** occupied_keys, size_t* n_occupied);

/*
 * updateNode(key, occupied) for each key (hit/miss update with clamping).
 * With `lazy` the inner nodes are not refreshed (as octomap_server does);
 * call nbv_octree_update_inner() after the batch.
 */
int nbv_octree_update_keys(nbv_octree* tree, const uint16_t* keys, size_t n, int occupied, int lazy);
/* updateInnerOccupancy(): refresh inner nodes after lazy updates. */
int nbv_octree_update_inner(nbv_octree* tree);
/* setNodeValue(key, log_odds[i]) for each key (clamped to the thresholds). */
int nbv_octree_set_keys(nbv_octree* tree, const uint16_t* keys, const float* log_odds, size_t n);

/*
 * castRay: 1 when an occupied voxel is hit (its centre in end3), 0 when
 * not within max_range (< 0: unlimited) or when an unknown voxel stops the
 * ray (ignore_unknown = 0); NBV_ERROR on bad input.
 */
int nbv_octree_cast_ray(const nbv_octree* tree, const double* origin3, const double* direction3,
                        int ignore_unknown, double max_range, double* end3);

/*
 * Leaves intersecting the box [min3, max3]: writes at most `capacity` into
 * `out` and returns the total count (call again with a larger buffer when
 * it exceeds capacity); NBV_ERROR (as (size_t)-1) on failure.
 */
size_t nbv_octree_leaves_bbx(const nbv_octree* tree, const double* min3, const double* max3,
                             nbv_leaf* out, size_t capacity);
/* Every leaf, same protocol. */
size_t nbv_octree_leaves(const nbv_octree* tree, nbv_leaf* out, size_t capacity);

/*
 * Column maxima: for each column (kx0 + i, ky0 + j), i < width, j < height,
 * the largest log-odds of the voxels with z keys in [kz0, kz1], written to
 * out[j * width + i] where it exceeds the value there (the caller fills
 * `out` with -infinity: no observed voxel). One walk of the
 * tree that skips every subtree outside the box, so that the caller gets a
 * grid without a leaf list in between.
 */
int nbv_octree_column_max(const nbv_octree* tree, uint16_t kx0, uint16_t ky0, size_t width,
                          size_t height, uint16_t kz0, uint16_t kz1, float* out);

/*
 * Serialisation into the tree's scratch buffer (valid until the next call):
 *   kind 0: writeData, the `data` of a full octomap_msgs/Octomap;
 *   kind 1: a complete .ot file (header + full data);
 *   kind 2: a complete .bt file (binary, max-likelihood; the tree is not pruned).
 */
int nbv_octree_write(nbv_octree* tree, int kind, const uint8_t** bytes, size_t* len);

/*
 * A tree from full data (OcTree::readData) of a tree with id "OcTree".
 * The caller must have validated the stream's structure: OctoMap itself
 * does not stop at the end of truncated data.
 */
nbv_octree* nbv_octree_read_full_data(double resolution, const uint8_t* bytes, size_t len);

#ifdef __cplusplus
}
#endif

#endif
