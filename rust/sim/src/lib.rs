//! # nbv-sim
//!
//! The paper's simulations (Sec. V) without Gazebo: box worlds, a depth
//! camera, and mapping into OctoMap through the range-aware insertion.

pub mod camera;
pub mod canny;
pub mod draw;
pub mod episode;
pub mod experiment;
pub mod fine_map;
pub mod noise;
pub mod robot;
pub mod sensitivity;
pub mod sensor;
pub mod variation;
pub mod world;

pub use camera::{CameraModel, DepthImage, Renderer};
pub use sensor::Sensor;
pub use variation::Variation;
pub use world::{Aabb, Start, World};

use nbv_core::Pose2;
use nbv_octomap::{OcTree, RangeAwareMapper};

/// Maps `views` (noise-free) of `world` into a new tree: what a robot would
/// know after looking from each pose. Returns the tree.
pub fn map_views(
    world: &World,
    camera: &CameraModel,
    mapper: &RangeAwareMapper,
    views: &[Pose2],
    stride: usize,
) -> nbv_octomap::Result<OcTree> {
    let mut tree = mapper.new_tree()?;
    let mut sensor = Sensor::exact(camera, stride);
    for pose in views {
        sensor.frame(world, pose);
        let (origin, cloud) = sensor.cloud_in_map(pose);
        mapper.insert(&mut tree, origin, cloud)?;
    }
    Ok(tree)
}
