// nbv_sim_node: the project's simulator as an ordinary ROS robot, so that
// move_base, a mapper and the planner run without Gazebo. The robot is a
// unicycle with a Jackal's limits and its 0.51 m x 0.43 m body, which stops
// at the world's boxes (a step that would touch one is refused); its depth
// camera has the paper's noise model (the Rust simulator, nbv_sim_ffi.h).
//
// Subscribes: cmd_vel (geometry_msgs/Twist); ~fault (std_msgs/String), the
//             faults a real robot's inputs have, for the fault suite:
//             "cloud_silence S" (no clouds for S seconds), "tf_silence S"
//             (no odom -> base_link for S seconds), "localisation_jump DX DY
//             DYAW_DEG" (map -> odom moves by that much, as when a
//             localisation fix arrives), "clock_back S" (with ~clock: the
//             simulation's time jumps S seconds back, as when a simulator
//             restarts or a bag loops).
// Publishes:  odom (nav_msgs/Odometry), cloud (sensor_msgs/PointCloud2, in
//             the camera frame, at ~camera_rate), world (visualization_msgs/
//             MarkerArray, latched: the goal), contacts (std_msgs/UInt64,
//             latched: the steps refused so far because the body would have
//             touched a box, a simulated bumper), tf map -> odom -> base_link ->
//             camera (map -> odom is the identity until a localisation_jump;
//             odom -> base_link and odom are the robot's odometry, which
//             drifts as the episodes' does); ~world_offset (parameter set at
//             start, [dx, dy]: the world lies at the run's offset against the
//             map grid, so a point (x, y) of the world file is at
//             (x + dx, y + dy) in the map frame).
// Parameters: ~world (open | room | FILE.toml), ~noise (low | high | none),
//             ~seed (1: draws the run as `nbv episode --seed` draws it: the
//             noise and the run-to-run variation), ~deterministic (false:
//             true turns the variation off, as --deterministic does),
//             ~odometry_drift (true: false keeps the odometry exact, as a
//             localised robot's map pose is, for runs longer than an
//             episode), ~start ("x,y,yaw_deg" in the world file's frame;
//             default the Open world's right start 3,-6,90), ~camera_rate (4.0 Hz: as fast as the
//             mapper integrates under move_base, see nbv_move_base.launch),
//             ~cloud_stride (2: every second pixel in both directions),
//             ~control_rate (20 Hz), ~cmd_timeout (0.5 s: a silent
//             cmd_vel stops the robot), ~map_frame, ~odom_frame,
//             ~base_frame, ~camera_frame, ~clock (false: with true the node
//             publishes /clock, its own time from 100 s on, advanced one
//             control step per wall-clock step; set /use_sim_time for every
//             node, as sim_demo.launch sim_time:=true does).
#include <nbv_planner/nbv_sim_ffi.h>

#include <geometry_msgs/TransformStamped.h>
#include <geometry_msgs/Twist.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/String.h>
#include <std_msgs/UInt64.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <tf2/LinearMath/Quaternion.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>
#include <visualization_msgs/MarkerArray.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

geometry_msgs::Quaternion yawToMsg(double yaw) {
  tf2::Quaternion q;
  q.setRPY(0, 0, yaw);
  geometry_msgs::Quaternion m;
  m.x = q.x();
  m.y = q.y();
  m.z = q.z();
  m.w = q.w();
  return m;
}

class SimNode {
 public:
  SimNode() : pnh_("~") {
    std::string world = "open", noise = "low", start = "3,-6,90";
    int seed = 1;
    bool deterministic = false, odometry_drift = true;
    pnh_.param("deterministic", deterministic, deterministic);
    pnh_.param("odometry_drift", odometry_drift, odometry_drift);
    pnh_.param("world", world, world);
    pnh_.param("noise", noise, noise);
    pnh_.param("seed", seed, seed);
    pnh_.param("start", start, start);
    pnh_.param("camera_rate", camera_rate_, camera_rate_);
    pnh_.param("cloud_stride", cloud_stride_, cloud_stride_);
    pnh_.param("control_rate", control_rate_, control_rate_);
    pnh_.param("cmd_timeout", cmd_timeout_, cmd_timeout_);
    pnh_.param<std::string>("map_frame", map_frame_, "map");
    pnh_.param<std::string>("odom_frame", odom_frame_, "odom");
    pnh_.param<std::string>("base_frame", base_frame_, "base_link");
    pnh_.param<std::string>("camera_frame", camera_frame_, "camera");
    pnh_.param("clock", clock_, clock_);
    if (!(camera_rate_ > 0 && control_rate_ > 0 && cloud_stride_ >= 1 && cmd_timeout_ > 0)) {
      throw std::runtime_error("camera_rate, control_rate, cmd_timeout must be > 0 and cloud_stride >= 1");
    }
    NbvPose s{};
    double yaw_deg = 0;
    if (std::sscanf(start.c_str(), "%lf,%lf,%lf", &s.x, &s.y, &yaw_deg) != 3) {
      throw std::runtime_error("~start must be \"x,y,yaw_deg\", got \"" + start + "\"");
    }
    s.yaw = yaw_deg * M_PI / 180.0;
    sim_ = nbv_sim_new(world.c_str(), noise.c_str(), static_cast<uint64_t>(seed), s, deterministic, odometry_drift);
    if (!sim_) throw std::runtime_error(nbv_last_error());
    NbvPoint offset{};
    if (nbv_sim_camera(sim_, &camera_) != NBV_STATUS_OK || nbv_sim_offset(sim_, &offset) != NBV_STATUS_OK) {
      throw std::runtime_error(nbv_last_error());
    }
    pnh_.setParam("world_offset", std::vector<double>{offset.x, offset.y});
    pose_ = NbvPose{s.x + offset.x, s.y + offset.y, s.yaw};

    ros::NodeHandle nh;
    if (clock_) clock_pub_ = nh.advertise<rosgraph_msgs::Clock>("/clock", 10);
    odom_pub_ = nh.advertise<nav_msgs::Odometry>("odom", 10);
    cloud_pub_ = nh.advertise<sensor_msgs::PointCloud2>("cloud", 2);
    world_pub_ = nh.advertise<visualization_msgs::MarkerArray>("world", 1, true);
    contacts_pub_ = nh.advertise<std_msgs::UInt64>("contacts", 1, true);
    publishContacts();
    cmd_sub_ = nh.subscribe("cmd_vel", 10, &SimNode::onCmd, this);
    fault_sub_ = pnh_.subscribe("fault", 10, &SimNode::onFault, this);
    publishStatic();
    publishWorld();
    last_cmd_ = now();
    if (clock_) {
      // The node is the clock: ros::Time::now() here would only echo the
      // /clock it published, late, so it keeps the time itself.
      wall_timer_ = nh.createWallTimer(ros::WallDuration(1.0 / control_rate_), &SimNode::onTick, this);
    } else {
      control_timer_ = nh.createTimer(ros::Duration(1.0 / control_rate_), &SimNode::onControl, this);
      camera_timer_ = nh.createTimer(ros::Duration(1.0 / camera_rate_), &SimNode::onCamera, this);
    }
    ROS_INFO("nbv_sim_node: %s world, %s noise, seed %d%s, world offset (%.3f, %.3f) m, robot at (%.2f, %.2f, %.0f deg)",
             world.c_str(), noise.c_str(), seed,
             deterministic ? ", deterministic" : (odometry_drift ? "" : ", no odometry drift"), offset.x, offset.y,
             pose_.x, pose_.y, yaw_deg);
  }
  ~SimNode() { nbv_sim_free(sim_); }
  SimNode(const SimNode&) = delete;
  SimNode& operator=(const SimNode&) = delete;

 private:
  void onCmd(const geometry_msgs::Twist::ConstPtr& cmd) {
    if (!std::isfinite(cmd->linear.x) || !std::isfinite(cmd->angular.z)) {
      ROS_WARN_THROTTLE(5.0, "nbv_sim_node: ignoring a non-finite cmd_vel");
      return;
    }
    v_cmd_ = cmd->linear.x;
    w_cmd_ = cmd->angular.z;
    last_cmd_ = now();
  }

  ros::Time now() const { return clock_ ? sim_now_ : ros::Time::now(); }

  // With ~clock: one control step of simulated time per wall-clock step,
  // the camera every control_rate / camera_rate steps.
  void onTick(const ros::WallTimerEvent&) {
    sim_now_ += ros::Duration(1.0 / control_rate_);
    rosgraph_msgs::Clock c;
    c.clock = sim_now_;
    clock_pub_.publish(c);
    onControl(ros::TimerEvent());
    camera_phase_ += camera_rate_ / control_rate_;
    if (camera_phase_ >= 1.0 - 1e-9) {
      camera_phase_ -= 1.0;
      onCamera(ros::TimerEvent());
    }
  }

  // Callbacks and timers all run in ros::spin()'s one thread: the fault
  // state needs no lock.
  void onFault(const std_msgs::String::ConstPtr& m) {
    char name[32] = {0};
    double a = 0, b = 0, c = 0;
    const int n = std::sscanf(m->data.c_str(), "%31s %lf %lf %lf", name, &a, &b, &c);
    const std::string what = n >= 1 ? name : "";
    const ros::Time now = this->now();
    if (what == "clock_back" && n == 2 && clock_ && std::isfinite(a) && a >= 0) {
      sim_now_ = ros::Time(std::max(1.0, sim_now_.toSec() - a));
      // Everything stamped "later" than the new time is from the old run.
      last_cmd_ = cloud_quiet_until_ = tf_quiet_until_ = ros::Time();
      last_stamp_ = ros::Time();
      publishStatic();
    } else if (what == "cloud_silence" && n == 2 && std::isfinite(a) && a >= 0) {
      cloud_quiet_until_ = now + ros::Duration(a);
    } else if (what == "tf_silence" && n == 2 && std::isfinite(a) && a >= 0) {
      tf_quiet_until_ = now + ros::Duration(a);
    } else if (what == "localisation_jump" && n == 4 && std::isfinite(a) && std::isfinite(b) && std::isfinite(c)) {
      // The correction is applied in the map frame: map -> odom moves by
      // (a, b) and turns by c about the robot, which the map then sees there.
      const double dyaw = c * M_PI / 180.0;
      const double rx = map_odom_.x + std::cos(map_odom_.yaw) * pose_.x - std::sin(map_odom_.yaw) * pose_.y;
      const double ry = map_odom_.y + std::sin(map_odom_.yaw) * pose_.x + std::cos(map_odom_.yaw) * pose_.y;
      const double ox = map_odom_.x - rx, oy = map_odom_.y - ry;
      map_odom_.x = rx + a + std::cos(dyaw) * ox - std::sin(dyaw) * oy;
      map_odom_.y = ry + b + std::sin(dyaw) * ox + std::cos(dyaw) * oy;
      map_odom_.yaw += dyaw;
      publishStatic();
    } else {
      ROS_ERROR("nbv_sim_node: unknown fault \"%s\" on ~fault (cloud_silence S, tf_silence S, "
                "localisation_jump DX DY DYAW_DEG, clock_back S with ~clock)",
                m->data.c_str());
      return;
    }
    ROS_WARN("nbv_sim_node: fault \"%s\"", m->data.c_str());
  }

  void onControl(const ros::TimerEvent&) {
    const ros::Time now = this->now();
    if ((now - last_cmd_).toSec() > cmd_timeout_) v_cmd_ = w_cmd_ = 0.0;
    double v = 0, w = 0;
    if (nbv_sim_step(sim_, v_cmd_, w_cmd_, 1.0 / control_rate_, &pose_, &v, &w) != NBV_STATUS_OK) {
      ROS_ERROR_THROTTLE(5.0, "nbv_sim_node: %s", nbv_last_error());
      return;
    }
    geometry_msgs::TransformStamped t;
    t.header.stamp = now;
    t.header.frame_id = odom_frame_;
    t.child_frame_id = base_frame_;
    t.transform.translation.x = pose_.x;
    t.transform.translation.y = pose_.y;
    t.transform.rotation = yawToMsg(pose_.yaw);
    if (now >= tf_quiet_until_) tf_.sendTransform(t);
    nav_msgs::Odometry o;
    o.header = t.header;
    o.child_frame_id = base_frame_;
    o.pose.pose.position.x = pose_.x;
    o.pose.pose.position.y = pose_.y;
    o.pose.pose.orientation = t.transform.rotation;
    o.twist.twist.linear.x = v;
    o.twist.twist.angular.z = w;
    odom_pub_.publish(o);
    last_stamp_ = now;
    publishContacts();
  }

  // Latched, and only when the count changed: a bumper's event, not a stream.
  void publishContacts() {
    uint64_t n = 0;
    if (nbv_sim_contacts(sim_, &n) != NBV_STATUS_OK || (published_contacts_ && n == contacts_)) return;
    if (n > contacts_) {
      ROS_WARN_THROTTLE(2.0, "nbv_sim_node: the robot's body touched a box at (%.2f, %.2f, %.0f deg); %lu contacts",
                        pose_.x, pose_.y, pose_.yaw * 180.0 / M_PI, static_cast<unsigned long>(n));
    }
    contacts_ = n;
    std_msgs::UInt64 m;
    m.data = n;
    contacts_pub_.publish(m);
    published_contacts_ = true;
  }

  void onCamera(const ros::TimerEvent&) {
    if (last_stamp_.isZero()) return;  // no tf of the robot yet
    if (now() < cloud_quiet_until_) return;
    const float* xyz = nullptr;
    size_t n = 0;
    // The frame is taken at the pose last sent on tf, and stamped with it.
    if (nbv_sim_cloud(sim_, static_cast<size_t>(cloud_stride_), &xyz, &n) != NBV_STATUS_OK) {
      ROS_ERROR_THROTTLE(5.0, "nbv_sim_node: %s", nbv_last_error());
      return;
    }
    sensor_msgs::PointCloud2 cloud;
    cloud.header.stamp = last_stamp_;
    cloud.header.frame_id = camera_frame_;
    sensor_msgs::PointCloud2Modifier mod(cloud);
    mod.setPointCloud2FieldsByString(1, "xyz");
    mod.resize(n);
    sensor_msgs::PointCloud2Iterator<float> x(cloud, "x"), y(cloud, "y"), z(cloud, "z");
    for (size_t i = 0; i < n; ++i, ++x, ++y, ++z) {
      *x = xyz[3 * i];
      *y = xyz[3 * i + 1];
      *z = xyz[3 * i + 2];
    }
    cloud_pub_.publish(cloud);
  }

  void publishStatic() {
    geometry_msgs::TransformStamped map_odom, base_camera;
    map_odom.header.stamp = base_camera.header.stamp = now();
    map_odom.header.frame_id = map_frame_;
    map_odom.child_frame_id = odom_frame_;
    map_odom.transform.translation.x = map_odom_.x;
    map_odom.transform.translation.y = map_odom_.y;
    map_odom.transform.rotation = yawToMsg(map_odom_.yaw);
    base_camera.header.frame_id = base_frame_;
    base_camera.child_frame_id = camera_frame_;
    base_camera.transform.translation.z = camera_.height_m;
    base_camera.transform.rotation.w = 1.0;
    static_tf_.sendTransform(std::vector<geometry_msgs::TransformStamped>{map_odom, base_camera});
  }

  void publishWorld() {
    NbvPoint goal{};
    double radius = 0;
    if (nbv_sim_goal(sim_, &goal, &radius) != NBV_STATUS_OK) return;
    visualization_msgs::Marker m;
    m.header.frame_id = map_frame_;
    m.ns = "goal";
    m.type = visualization_msgs::Marker::CYLINDER;
    m.pose.position.x = goal.x;
    m.pose.position.y = goal.y;
    m.pose.orientation.w = 1.0;
    m.scale.x = m.scale.y = 2 * radius;
    m.scale.z = 0.02;
    m.color.g = 0.8f;
    m.color.a = 0.5f;
    visualization_msgs::MarkerArray a;
    a.markers.push_back(m);
    world_pub_.publish(a);
  }

  ros::NodeHandle pnh_;
  NbvSimHandle* sim_ = nullptr;
  NbvSimCamera camera_{};
  NbvPose pose_{};
  double camera_rate_ = 4.0, control_rate_ = 20.0, cmd_timeout_ = 0.5;
  int cloud_stride_ = 2;
  double v_cmd_ = 0, w_cmd_ = 0;
  ros::Time last_cmd_, last_stamp_, cloud_quiet_until_, tf_quiet_until_;
  bool clock_ = false;
  ros::Time sim_now_{100.0};
  double camera_phase_ = 0.0;
  ros::Publisher clock_pub_;
  ros::WallTimer wall_timer_;
  NbvPose map_odom_{};
  std::string map_frame_, odom_frame_, base_frame_, camera_frame_;
  tf2_ros::TransformBroadcaster tf_;
  tf2_ros::StaticTransformBroadcaster static_tf_;
  ros::Publisher odom_pub_, cloud_pub_, world_pub_, contacts_pub_;
  uint64_t contacts_ = 0;
  bool published_contacts_ = false;
  ros::Subscriber cmd_sub_, fault_sub_;
  ros::Timer control_timer_, camera_timer_;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "nbv_sim_node");
  try {
    SimNode node;
    ros::spin();
  } catch (const std::exception& e) {
    ROS_FATAL("nbv_sim_node: %s", e.what());
    return 1;
  }
  return 0;
}
