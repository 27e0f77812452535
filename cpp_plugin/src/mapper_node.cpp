// nbv_mapper: builds a full OctoMap from a point cloud as octomap_server
// does, but with the paper's range-aware clamping (Sec. V-B): hits between
// 3.5 m and the 7 m mapping range, above the ground, raise a voxel to 0.7 at
// most. The insertion is the Rust one the simulator uses (nbv_mapper_*).
//
// Subscribes: cloud_in (sensor_msgs/PointCloud2), tf.
// Publishes:  octomap_full (octomap_msgs/Octomap, latched).
// Parameters: ~frame_id (map), ~resolution (0.25), ~max_range (7.0),
//             ~reliable_range (3.5), ~ground_z (0.0), ~rate (2.0 Hz, the
//             paper's: clouds arriving faster are thinned to this rate; 0
//             integrates every cloud).
#include <nbv_planner/nbv_planner_ffi.h>
#include <nbv_planner/octomap_message.h>
#include <ros/ros.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <tf2/LinearMath/Transform.h>
#include <tf2_geometry_msgs/tf2_geometry_msgs.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include <cmath>
#include <vector>

namespace {

class Mapper {
 public:
  Mapper() : pnh_("~"), listener_(tf_) {
    pnh_.param<std::string>("frame_id", frame_, "map");
    double resolution = 0.25, max_range = 7.0, reliable = 3.5, ground = 0.0;
    pnh_.param("resolution", resolution, resolution);
    pnh_.param("max_range", max_range, max_range);
    pnh_.param("reliable_range", reliable, reliable);
    pnh_.param("ground_z", ground, ground);
    pnh_.param("rate", rate_, rate_);
    resolution_ = resolution;
    map_ = nbv_mapper_new(resolution, max_range, reliable, ground);
    if (!map_) {
      ROS_ERROR("nbv_mapper: bad parameters (%s); using resolution 0.25, range 7, reliable 3.5, ground 0",
                nbv_last_error());
      resolution_ = 0.25;
      map_ = nbv_mapper_new(0.25, 7.0, 3.5, 0.0);
    }
    ros::NodeHandle nh;
    pub_ = nbv_planner::encodeOctomap(frame_, 0, ros::Time(0), false, "OcTree", resolution_, nullptr, 0)
               .advertise(nh, "octomap_full", 1, true);
    sub_ = nh.subscribe("cloud_in", 2, &Mapper::onCloud, this);
  }
  ~Mapper() { nbv_mapper_free(map_); }

 private:
  void onCloud(const sensor_msgs::PointCloud2::ConstPtr& cloud) {
    const std::string& topic = sub_.getTopic();
    // Time that runs backwards (a simulation or a bag restarting) would
    // make every later cloud look too early for the rate below, forever:
    // start the rate afresh. tf2's listener clears its own buffer then.
    // The clock, not the stamps, says so (as tf2's listener decides): an
    // older stamp alone may be a cloud that arrived late.
    const ros::Time now = ros::Time::now();
    if (now < last_now_) {
      ROS_WARN("nbv_mapper: %s: time went back %.1f s; thinning to ~rate starts afresh", topic.c_str(),
               (last_now_ - now).toSec());
      last_ = ros::Time();
    }
    last_now_ = now;
    // A malformed cloud is reported whenever it comes, not only when the
    // thinning below would have taken it: first a scan up to the first
    // finite point (at once for a camera's cloud).
    try {
      sensor_msgs::PointCloud2ConstIterator<float> x(*cloud, "x"), y(*cloud, "y"), z(*cloud, "z");
      while (x != x.end() && !(std::isfinite(*x) && std::isfinite(*y) && std::isfinite(*z))) ++x, ++y, ++z;
      // A depth camera always sees something: a cloud with no finite point
      // carries no information, and inserting it would only republish the map.
      if (!(x != x.end())) {  // the iterator has only !=
        ROS_ERROR_THROTTLE(5.0, "nbv_mapper: %s: a cloud of %u x %u points with none finite; ignored", topic.c_str(),
                           cloud->width, cloud->height);
        return;
      }
    } catch (const std::exception& e) {
      ROS_ERROR_THROTTLE(5.0, "nbv_mapper: %s: cloud without float x, y, z fields: %s", topic.c_str(), e.what());
      return;
    }
    // At most `rate` clouds a second; one up to a quarter period early is
    // taken, so a camera publishing at exactly `rate` (with timer jitter)
    // loses none and a faster one is thinned evenly.
    if (rate_ > 0 && !last_.isZero() && (cloud->header.stamp - last_).toSec() < 0.75 / rate_) return;
    geometry_msgs::TransformStamped t;
    try {
      t = tf_.lookupTransform(frame_, cloud->header.frame_id, cloud->header.stamp, ros::Duration(0.2));
    } catch (const tf2::TransformException& e) {
      ROS_WARN_THROTTLE(5.0, "nbv_mapper: %s: no transform %s <- %s: %s", topic.c_str(), frame_.c_str(),
                        cloud->header.frame_id.c_str(), e.what());
      return;
    }
    tf2::Transform map_from_sensor;
    tf2::fromMsg(t.transform, map_from_sensor);
    std::vector<float> xyz;
    xyz.reserve(3 * cloud->width * cloud->height);
    // The fields were checked above.
    sensor_msgs::PointCloud2ConstIterator<float> x(*cloud, "x"), y(*cloud, "y"), z(*cloud, "z");
    for (; x != x.end(); ++x, ++y, ++z) {
      if (!std::isfinite(*x) || !std::isfinite(*y) || !std::isfinite(*z)) continue;  // organised clouds hold NaNs
      tf2::Vector3 p = map_from_sensor * tf2::Vector3(*x, *y, *z);
      xyz.push_back(static_cast<float>(p.x()));
      xyz.push_back(static_cast<float>(p.y()));
      xyz.push_back(static_cast<float>(p.z()));
    }
    const tf2::Vector3 o = map_from_sensor.getOrigin();
    const double origin[3] = {o.x(), o.y(), o.z()};
    if (nbv_mapper_insert(map_, origin, xyz.data(), xyz.size() / 3) != NBV_STATUS_OK) {
      ROS_ERROR_THROTTLE(5.0, "nbv_mapper: %s: cloud refused: %s", topic.c_str(), nbv_last_error());
      return;
    }
    last_ = cloud->header.stamp;
    const uint8_t* data = nullptr;
    size_t len = 0;
    if (nbv_mapper_full_data(map_, &data, &len) != NBV_STATUS_OK) {
      ROS_ERROR("nbv_mapper: %s", nbv_last_error());
      return;
    }
    pub_.publish(nbv_planner::encodeOctomap(frame_, ++seq_, cloud->header.stamp, false, "OcTree", resolution_, data, len));
  }

  ros::NodeHandle pnh_;
  tf2_ros::Buffer tf_;
  tf2_ros::TransformListener listener_;
  std::string frame_;
  double rate_ = 2.0;
  double resolution_ = 0.25;
  NbvMapperHandle* map_ = nullptr;
  ros::Publisher pub_;
  ros::Subscriber sub_;
  ros::Time last_, last_now_;
  uint32_t seq_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "nbv_mapper");
  Mapper mapper;
  ros::spin();
  return 0;
}
