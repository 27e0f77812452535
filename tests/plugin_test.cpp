// rostest of the move_base plugins, loaded the way move_base loads them:
// through pluginlib, by name, as nav_core::BaseGlobalPlanner.
#include <algorithm>
#include <atomic>
#include <thread>

#include <dynamic_reconfigure/ConfigDescription.h>
#include <dynamic_reconfigure/Reconfigure.h>
#include <geometry_msgs/PoseStamped.h>
#include <gtest/gtest.h>
#include <nav_core/base_global_planner.h>
#include <nav_msgs/GetPlan.h>
#include <nav_msgs/OccupancyGrid.h>
#include <nav_msgs/Path.h>
#include <nbv_planner/nbv_planner_ffi.h>
#include <nbv_planner/octomap_message.h>
#include <pluginlib/class_loader.hpp>
#include <ros/ros.h>
#include <ros/topic.h>
#include <std_msgs/String.h>
#include <tf2/LinearMath/Quaternion.h>
#include <topic_tools/shape_shifter.h>
#include <visualization_msgs/Marker.h>
#include <visualization_msgs/MarkerArray.h>

#include <rosgraph_msgs/Log.h>
#include <tf2/utils.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_listener.h>

#ifdef NBV_HAVE_COSTMAP_2D
#include <costmap_2d/costmap_2d_ros.h>
#include <nbv_planner/costmap_obstacles.h>
#endif

#include "test_scene.h"

#include <initializer_list>
#include <mutex>

#include <boost/shared_ptr.hpp>
#include <cmath>
#include <limits>
#include <sstream>

namespace {

pluginlib::ClassLoader<nav_core::BaseGlobalPlanner>& loader() {
  // Outlives every plugin instance, as in move_base, and is never
  // destroyed: as a static object its destructor would run at exit after
  // class_loader's own statics are gone and crash in unloadLibrary (seen
  // under gdb: SIGSEGV in class_loader::impl::findLoadedLibrary).
  static auto* l = new pluginlib::ClassLoader<nav_core::BaseGlobalPlanner>("nav_core", "nav_core::BaseGlobalPlanner");
  return *l;
}

geometry_msgs::PoseStamped pose(double x, double y, double yaw, const std::string& frame = "map") {
  geometry_msgs::PoseStamped p;
  p.header.frame_id = frame;
  p.header.stamp = ros::Time::now();
  p.pose.position.x = x;
  p.pose.position.y = y;
  tf2::Quaternion q;
  q.setRPY(0, 0, yaw);
  p.pose.orientation.x = q.x();
  p.pose.orientation.y = q.y();
  p.pose.orientation.z = q.z();
  p.pose.orientation.w = q.w();
  return p;
}

// An octomap_msgs/Octomap message (see octomap_message.h).
topic_tools::ShapeShifter octomapMessage(const std::string& data, bool binary, const std::string& id = "OcTree") {
  return nbv_planner::encodeOctomap("map", 1, ros::Time(1, 0), binary, id, 0.25,
                                    reinterpret_cast<const uint8_t*>(data.data()), data.size());
}

boost::shared_ptr<nav_core::BaseGlobalPlanner> make(const std::string& cls, const std::string& name) {
  auto p = loader().createInstance(cls);
  p->initialize(name, nullptr);
  return p;
}

// Plans until the planner has a map (it arrives asynchronously).
bool planWhenReady(nav_core::BaseGlobalPlanner& p, const geometry_msgs::PoseStamped& s,
                   const geometry_msgs::PoseStamped& g, std::vector<geometry_msgs::PoseStamped>& plan) {
  for (int k = 0; k < 50; ++k) {
    if (p.makePlan(s, g, plan)) return true;
    ros::Duration(0.1).sleep();
  }
  return false;
}

}  // namespace

TEST(Plugin, LoadsByNameAndReadsParameters) {
  auto declared = loader().getDeclaredClasses();
  EXPECT_NE(std::find(declared.begin(), declared.end(), "nbv_planner/NBVPlanner"), declared.end());
  EXPECT_NE(std::find(declared.begin(), declared.end(), "nbv_planner/ThresholdPlanner"), declared.end());
  ros::NodeHandle pnh("~");
  pnh.setParam("NBVPlanner/alpha", 0.7);
  pnh.setParam("NBVPlanner/beta", std::string("two"));  // wrong type: reported, default kept
  pnh.setParam("NBVPlanner/c_n", 3);
  pnh.setParam("NBVPlanner/nbv_yaw_tolerance_deg", 30.0);
  pnh.setParam("NBVPlanner/r_rrt_m", 12.5);
  pnh.setParam("NBVPlanner/nbv_reached_driving", true);
  pnh.setParam("NBVPlanner/variant", std::string("opt"));
  auto nbv = make("nbv_planner/NBVPlanner", "NBVPlanner");
  auto params = ros::topic::waitForMessage<std_msgs::String>(pnh.getNamespace() + "/NBVPlanner/effective_params",
                                                             ros::Duration(5.0));
  ASSERT_TRUE(params);
  EXPECT_NE(params->data.find("alpha = 0.7"), std::string::npos) << params->data;
  EXPECT_NE(params->data.find("c_n = 3"), std::string::npos) << params->data;
  // effective_params is every parameter the planner runs with: beta at its default.
  EXPECT_NE(params->data.find("\nbeta = 2.0\n"), std::string::npos) << params->data;
  // Numbers as a user writes them: 30.0, not 3e+01.
  EXPECT_NE(params->data.find("nbv_yaw_tolerance_deg = 30.0\n"), std::string::npos) << params->data;
  EXPECT_NE(params->data.find("r_rrt_m = 12.5\n"), std::string::npos) << params->data;
  EXPECT_NE(params->data.find("nbv_reached_driving = true\n"), std::string::npos) << params->data;
  EXPECT_NE(params->data.find("variant = \"opt\"\n"), std::string::npos) << params->data;
  // In move_base the search is bounded by default.
  EXPECT_NE(params->data.find("time_budget_ms = 100.0"), std::string::npos) << params->data;
  // Each planner reads its own namespace.
  pnh.setParam("ThresholdPlanner/baseline_threshold", 0.4);
  auto base = make("nbv_planner/ThresholdPlanner", "ThresholdPlanner");
  EXPECT_TRUE(base != nullptr);
  auto tparams = ros::topic::waitForMessage<std_msgs::String>(
      pnh.getNamespace() + "/ThresholdPlanner/effective_params", ros::Duration(5.0));
  ASSERT_TRUE(tparams);
  EXPECT_NE(tparams->data.find("baseline_threshold = 0.4\n"), std::string::npos) << tparams->data;
  EXPECT_NE(tparams->data.find("\nalpha = 0.5\n"), std::string::npos) << tparams->data;
  // A variant the core does not know, or a string where a number belongs,
  // is reported and the default kept.
  pnh.setParam("NBVPlannerBad/variant", std::string("fastest"));
  pnh.setParam("NBVPlannerBad/opt_resolve_range_m", std::string("far"));
  pnh.setParam("NBVPlannerBad/alpha", 0.6);
  auto bad = make("nbv_planner/NBVPlanner", "NBVPlannerBad");
  EXPECT_TRUE(bad != nullptr);
  auto bparams = ros::topic::waitForMessage<std_msgs::String>(pnh.getNamespace() + "/NBVPlannerBad/effective_params",
                                                              ros::Duration(5.0));
  ASSERT_TRUE(bparams);
  EXPECT_NE(bparams->data.find("variant = \"paper\"\n"), std::string::npos) << bparams->data;
  EXPECT_NE(bparams->data.find("\nopt_resolve_range_m = 3.5\n"), std::string::npos) << bparams->data;
  EXPECT_NE(bparams->data.find("alpha = 0.6\n"), std::string::npos) << bparams->data;
}

namespace {
std::mutex rosout_mutex;
std::vector<rosgraph_msgs::Log> rosout;
void onRosout(const rosgraph_msgs::Log::ConstPtr& m) {
  std::lock_guard<std::mutex> lock(rosout_mutex);
  rosout.push_back(*m);
}

// The error lines logged so far that contain every one of `words`.
int errorsWith(std::initializer_list<const char*> words) {
  std::lock_guard<std::mutex> lock(rosout_mutex);
  int n = 0;
  for (const auto& m : rosout) {
    bool all = m.level == rosgraph_msgs::Log::ERROR;
    for (const char* w : words) all = all && m.msg.find(w) != std::string::npos;
    n += all;
  }
  return n;
}
}  // namespace

TEST(Plugin, ChecksItsParametersAsAWhole) {
  ros::NodeHandle nh, pnh("~");
  ros::Subscriber log_sub = nh.subscribe("/rosout", 1000, onRosout);
  ros::Duration(0.5).sleep();
  auto effective = [&](const std::string& name) {
    auto m = ros::topic::waitForMessage<std_msgs::String>(pnh.getNamespace() + "/" + name + "/effective_params",
                                                          ros::Duration(5.0));
    return m ? "\n" + m->data : std::string();
  };
  // Valid only together: both applied, and the lengths bounded by r_rrt_m too.
  pnh.setParam("NBVPlannerSet/num_candidates", 500);
  pnh.setParam("NBVPlannerSet/n_rel", 300);
  pnh.setParam("NBVPlannerSet/r_rrt_m", 8.0);
  pnh.setParam("NBVPlannerSet/relink_tolerance_m", 6.0);
  auto together = make("nbv_planner/NBVPlanner", "NBVPlannerSet");
  const std::string t = effective("NBVPlannerSet");
  EXPECT_NE(t.find("\nnum_candidates = 500\n"), std::string::npos) << t;
  EXPECT_NE(t.find("\nn_rel = 300\n"), std::string::npos) << t;
  EXPECT_NE(t.find("\nrelink_tolerance_m = 6.0\n"), std::string::npos) << t;
  EXPECT_EQ(errorsWith({"NBVPlannerSet"}), 0);
  // n_rel alone breaks the default num_candidates: refused, with the field
  // and the bound named; every other key still applied.
  pnh.setParam("NBVPlannerAlone/n_rel", 300);
  pnh.setParam("NBVPlannerAlone/alpha", 0.6);
  pnh.setParam("NBVPlannerAlone/camera/range_m", 5);
  auto alone = make("nbv_planner/NBVPlanner", "NBVPlannerAlone");
  const std::string a = effective("NBVPlannerAlone");
  EXPECT_NE(a.find("\nn_rel = 7\n"), std::string::npos) << a;
  EXPECT_NE(a.find("\nalpha = 0.6\n"), std::string::npos) << a;
  EXPECT_NE(a.find("\nrange_m = 5.0\n"), std::string::npos) << a;
  ros::Duration(1.0).sleep();
  EXPECT_EQ(errorsWith({"NBVPlannerAlone/n_rel", "num_candidates = 200"}), 1);
}

TEST(Plugin, EveryCoreParameterIsSettableFromRos) {
  // Each parameter of the core's list, set on the parameter server to its
  // default, is read and applied: none is missing from what the shim reads.
  ros::NodeHandle pnh("~");
  const size_t count = nbv_param_count();
  ASSERT_GT(count, 30u);
  std::vector<std::string> leaves;
  for (size_t i = 0; i < count; ++i) {
    NbvParamInfo info{};
    ASSERT_EQ(nbv_param_info(i, &info), NBV_STATUS_OK);
    const std::string name = std::string("NBVPlannerAll/") + info.name;
    const std::string d = info.default_toml;
    switch (info.kind) {
      case NBV_PARAM_KIND_INTEGER:
        pnh.setParam(name, std::stoi(d));
        break;
      case NBV_PARAM_KIND_BOOLEAN:
        pnh.setParam(name, d == "true");
        break;
      case NBV_PARAM_KIND_STRING:
        pnh.setParam(name, d.substr(1, d.size() - 2));
        break;
      default:
        pnh.setParam(name, std::stod(d));
    }
    std::string leaf = info.name;
    leaves.push_back("\n" + leaf.substr(leaf.find('/') + 1) + " = ");
  }
  auto nbv = make("nbv_planner/NBVPlanner", "NBVPlannerAll");
  ASSERT_TRUE(nbv != nullptr);
  auto params = ros::topic::waitForMessage<std_msgs::String>(pnh.getNamespace() + "/NBVPlannerAll/effective_params",
                                                             ros::Duration(5.0));
  ASSERT_TRUE(params);
  const std::string text = "\n" + params->data;
  for (const auto& l : leaves) EXPECT_NE(text.find(l), std::string::npos) << l << " missing from\n" << params->data;
}

TEST(Plugin, EndsOnTheGoalPlansFromATightSpotAndThrottlesItsErrors) {
  ros::NodeHandle nh;
  ros::Subscriber log_sub = nh.subscribe("/rosout", 1000, onRosout);
  auto base = make("nbv_planner/ThresholdPlanner", "ThresholdPlanner4");
  ros::Publisher pub = octomapMessage("", false).advertise(nh, "octomap_full", 1, true);
  pub.publish(octomapMessage(nbv_planner_test::wallSceneData(), false));
  std::vector<geometry_msgs::PoseStamped> plan;
  // A free goal: the plan ends on it, with its heading.
  ASSERT_TRUE(planWhenReady(*base, pose(0, 0, 0), pose(2, 0.5, 0.7), plan));
  EXPECT_NEAR(plan.back().pose.position.x, 2.0, 1e-9);
  EXPECT_NEAR(plan.back().pose.position.y, 0.5, 1e-9);
  EXPECT_NEAR(tf2::getYaw(plan.back().pose.orientation), 0.7, 1e-6);
  // The robot right in front of the wall (3 m ahead): its footprint touches
  // it, and it still gets a plan back.
  EXPECT_TRUE(base->makePlan(pose(2.75, 0, 0), pose(0, 0, 0), plan));
  // An unreachable goal (inside the wall) asked for at move_base's 10 Hz:
  // one error line, not one per call.
  ros::Duration(1.0).sleep();
  {
    std::lock_guard<std::mutex> lock(rosout_mutex);
    rosout.clear();
  }
  for (int k = 0; k < 20; ++k) {
    EXPECT_FALSE(base->makePlan(pose(0, 0, 0), pose(3.2, 0, 0), plan));
    ros::Duration(0.1).sleep();
  }
  ros::Duration(1.0).sleep();
  std::lock_guard<std::mutex> lock(rosout_mutex);
  int errors = 0;
  for (const auto& m : rosout) {
    if (m.level == rosgraph_msgs::Log::ERROR && m.msg.find("ThresholdPlanner") != std::string::npos) ++errors;
  }
  EXPECT_EQ(errors, 1);
}

TEST(Plugin, AnswersMakePlanQueriesAsNavfnDoes) {
  ros::NodeHandle nh, pnh("~");
  for (const char* cls : {"nbv_planner/ThresholdPlanner", "nbv_planner/NBVPlanner"}) {
    const std::string name = std::string(cls).substr(12) + "5";
    auto planner = make(cls, name);
    ros::ServiceClient client = nh.serviceClient<nav_msgs::GetPlan>(pnh.getNamespace() + "/" + name + "/make_plan");
    ASSERT_TRUE(client.waitForExistence(ros::Duration(5.0))) << name;
    ros::Publisher pub = octomapMessage("", false).advertise(nh, "octomap_full", 1, true);
    pub.publish(octomapMessage(nbv_planner_test::wallSceneData(), false));
    // move_base's own planning goes on as usual.
    std::vector<geometry_msgs::PoseStamped> plan;
    ASSERT_TRUE(planWhenReady(*planner, pose(0, 0, 0), pose(2, 0.5, 0.7), plan)) << name;
    // A query: a plan to the goal, in the map frame.
    nav_msgs::GetPlan srv;
    srv.request.start = pose(0, 0, 0);
    srv.request.goal = pose(2, -0.5, 0.3);
    ASSERT_TRUE(client.call(srv)) << name;
    ASSERT_FALSE(srv.response.plan.poses.empty()) << name;
    EXPECT_EQ(srv.response.plan.header.frame_id, "map");
    EXPECT_NEAR(srv.response.plan.poses.back().pose.position.x, 2.0, 1e-6) << name;
    EXPECT_NEAR(srv.response.plan.poses.back().pose.position.y, -0.5, 1e-6) << name;
    EXPECT_NEAR(srv.response.plan.poses.front().pose.position.x, 0.0, 1e-6) << name;
    // A goal inside the wall: the call succeeds with an empty plan.
    srv.request.goal = pose(3.2, 0, 0);
    ASSERT_TRUE(client.call(srv)) << name;
    EXPECT_TRUE(srv.response.plan.poses.empty()) << name;
    // A NaN start is refused the same way.
    srv.request.start.pose.position.x = std::nan("");
    srv.request.goal = pose(2, -0.5, 0.3);
    ASSERT_TRUE(client.call(srv)) << name;
    EXPECT_TRUE(srv.response.plan.poses.empty()) << name;
  }
}

namespace {
double doubleIn(const dynamic_reconfigure::Config& c, const std::string& name) {
  for (const auto& p : c.doubles)
    if (p.name == name) return p.value;
  return std::nan("");
}
std::string strIn(const dynamic_reconfigure::Config& c, const std::string& name) {
  for (const auto& p : c.strs)
    if (p.name == name) return p.value;
  return "<none>";
}
}  // namespace

namespace {
void ignoreMessage(const topic_tools::ShapeShifter::ConstPtr&) {}
}  // namespace

TEST(Plugin, ReconfiguresItsParametersWhileMoveBaseRuns) {
  ros::NodeHandle nh, pnh("~");
  auto planner = make("nbv_planner/NBVPlanner", "NBVPlannerDR");
  const std::string ns = pnh.getNamespace() + "/NBVPlannerDR";
  // What rqt_reconfigure draws: every parameter of the core's list.
  auto d = ros::topic::waitForMessage<dynamic_reconfigure::ConfigDescription>(ns + "/parameter_descriptions",
                                                                               ros::Duration(5.0));
  ASSERT_TRUE(d);
  ASSERT_EQ(d->groups.size(), 1u);
  EXPECT_EQ(d->groups[0].parameters.size(), nbv_param_count() + nbv_grid_setting_count());
  EXPECT_NEAR(doubleIn(d->dflt, "alpha"), 0.5, 1e-12);
  EXPECT_NEAR(doubleIn(d->dflt, "camera__range_m"), 7.0, 1e-12);
  // The sliders span the core's ranges.
  EXPECT_NEAR(doubleIn(d->min, "alpha"), 0.0, 1e-12);
  EXPECT_NEAR(doubleIn(d->max, "alpha"), 1.0, 1e-12);
  EXPECT_NEAR(doubleIn(d->max, "p_h"), 1.0, 1e-12);
  ros::Publisher pub = octomapMessage("", false).advertise(nh, "octomap_full", 1, true);
  pub.publish(octomapMessage(nbv_planner_test::wallSceneData(), false));
  std::vector<geometry_msgs::PoseStamped> plan;
  ASSERT_TRUE(planWhenReady(*planner, pose(0, 0, 0), pose(2, 0.5, 0.7), plan));
  // A change, as rqt_reconfigure sends it.
  dynamic_reconfigure::Reconfigure srv;
  dynamic_reconfigure::DoubleParameter alpha;
  alpha.name = "alpha";
  alpha.value = 0.3;
  srv.request.config.doubles.push_back(alpha);
  dynamic_reconfigure::StrParameter variant;
  variant.name = "variant";
  variant.value = "opt";
  srv.request.config.strs.push_back(variant);
  ASSERT_TRUE(ros::service::call(ns + "/set_parameters", srv));
  EXPECT_NEAR(doubleIn(srv.response.config, "alpha"), 0.3, 1e-12);
  auto params = ros::topic::waitForMessage<std_msgs::String>(ns + "/effective_params", ros::Duration(5.0));
  ASSERT_TRUE(params);
  EXPECT_NE(params->data.find("alpha = 0.3\n"), std::string::npos) << params->data;
  EXPECT_NE(params->data.find("variant = \"opt\"\n"), std::string::npos) << params->data;
  // And on the parameter server, as dynamic_reconfigure's servers leave it.
  double alpha_param = 0.0;
  EXPECT_TRUE(pnh.getParam("NBVPlannerDR/alpha", alpha_param));
  EXPECT_NEAR(alpha_param, 0.3, 1e-12);
  // The seed, a 64-bit value, travels whole as text.
  EXPECT_EQ(strIn(d->dflt, "seed"), "1");
  dynamic_reconfigure::Reconfigure seed_srv;
  dynamic_reconfigure::StrParameter seed;
  seed.name = "seed";
  seed.value = "18446744073709551615";
  seed_srv.request.config.strs.push_back(seed);
  ASSERT_TRUE(ros::service::call(ns + "/set_parameters", seed_srv));
  EXPECT_EQ(strIn(seed_srv.response.config, "seed"), "18446744073709551615");
  std::string seed_param;
  EXPECT_TRUE(pnh.getParam("NBVPlannerDR/seed", seed_param));
  EXPECT_EQ(seed_param, "18446744073709551615");
  // The planner goes on planning, with the latest map, at once.
  EXPECT_TRUE(planner->makePlan(pose(0, 0, 0), pose(2, 0.5, 0.7), plan));
  // A value the core refuses changes nothing.
  srv.request.config.strs.clear();
  srv.request.config.doubles[0].value = 7.0;
  ASSERT_TRUE(ros::service::call(ns + "/set_parameters", srv));
  EXPECT_NEAR(doubleIn(srv.response.config, "alpha"), 0.3, 1e-12);
  EXPECT_TRUE(planner->makePlan(pose(0, 0, 0), pose(2, 0.5, 0.7), plan));
  // The grid settings too, with the core's defaults and bounds: a planning
  // window whose margin leaves out the goal's surroundings is taken, and
  // the next plan is made in it; an impossible band is refused.
  EXPECT_NEAR(doubleIn(d->dflt, "window_margin_m"), nbv_grid_defaults().window_margin_m, 1e-12);
  EXPECT_NEAR(doubleIn(d->min, "window_margin_m"), 0.0, 1e-12);
  dynamic_reconfigure::Reconfigure grid_srv;
  dynamic_reconfigure::DoubleParameter margin;
  margin.name = "window_margin_m";
  margin.value = 1.5;
  grid_srv.request.config.doubles.push_back(margin);
  ASSERT_TRUE(ros::service::call(ns + "/set_parameters", grid_srv));
  EXPECT_NEAR(doubleIn(grid_srv.response.config, "window_margin_m"), 1.5, 1e-12);
  double margin_param = 0.0;
  EXPECT_TRUE(pnh.getParam("NBVPlannerDR/window_margin_m", margin_param));
  EXPECT_NEAR(margin_param, 1.5, 1e-12);
  auto cells_sub = nh.subscribe(ns + "/cells", 1, ignoreMessage);
  ros::Duration(0.3).sleep();
  ASSERT_TRUE(planner->makePlan(pose(0, 0, 0), pose(2, 0.5, 0.7), plan));
  auto window = ros::topic::waitForMessage<nav_msgs::OccupancyGrid>(ns + "/cells", ros::Duration(5.0));
  ASSERT_TRUE(window);
  // Start and goal 2 m apart along x, 1.5 m of margin: a window ~5 m wide.
  EXPECT_LT(window->info.width * window->info.resolution, 6.0);
  grid_srv.request.config.doubles[0].name = "band_min_z_m";
  grid_srv.request.config.doubles[0].value = 5.0;
  ASSERT_TRUE(ros::service::call(ns + "/set_parameters", grid_srv));
  EXPECT_NEAR(doubleIn(grid_srv.response.config, "band_min_z_m"), nbv_grid_defaults().band_min_z_m, 1e-12);
  EXPECT_NEAR(doubleIn(grid_srv.response.config, "window_margin_m"), 1.5, 1e-12);
}

#ifdef NBV_HAVE_COSTMAP_2D
TEST(Plugin, CountsTheCostmapsLethalCellsWhenAskedTo) {
  // A real Costmap2DROS with no layers (so nothing overwrites the cells set
  // here) and a static map -> base_link transform for it to find the robot.
  ros::NodeHandle pnh("~");
  pnh.setParam("costmap/global_frame", "map");
  pnh.setParam("costmap/robot_base_frame", "base_link");
  pnh.setParam("costmap/update_frequency", 0.0);
  pnh.setParam("costmap/publish_frequency", 0.0);
  pnh.setParam("costmap/width", 20.0);
  pnh.setParam("costmap/height", 20.0);
  pnh.setParam("costmap/resolution", 0.25);
  pnh.setParam("costmap/origin_x", -10.0);
  pnh.setParam("costmap/origin_y", -10.0);
  XmlRpc::XmlRpcValue no_layers;
  no_layers.setSize(0);
  pnh.setParam("costmap/plugins", no_layers);
  tf2_ros::StaticTransformBroadcaster broadcaster;
  geometry_msgs::TransformStamped t;
  t.header.stamp = ros::Time::now();
  t.header.frame_id = "map";
  t.child_frame_id = "base_link";
  t.transform.rotation.w = 1.0;
  broadcaster.sendTransform(t);
  tf2_ros::Buffer buffer;
  tf2_ros::TransformListener listener(buffer);
  ros::Duration(0.5).sleep();
  costmap_2d::Costmap2DROS costmap("costmap", buffer);
  // A wall across the way at x = 1.5 m, from y = -10 m to y = 1 m.
  costmap_2d::Costmap2D* grid = costmap.getCostmap();
  unsigned int mx = 0, my = 0;
  ASSERT_TRUE(grid->worldToMap(1.5, 0.0, mx, my));
  for (unsigned int y = 0; y < my + 4; ++y) grid->setCost(mx, y, costmap_2d::LETHAL_OBSTACLE);
  EXPECT_EQ(nbv_planner::lethalCells(*grid).size(), my + 4);

  ros::NodeHandle nh;
  ros::Publisher pub = octomapMessage("", false).advertise(nh, "octomap_full", 1, true);
  pub.publish(octomapMessage(nbv_planner_test::wallSceneData(), false));
  std::vector<geometry_msgs::PoseStamped> plan;
  auto plain = loader().createInstance("nbv_planner/ThresholdPlanner");
  plain->initialize("ThresholdPlanner5", &costmap);
  ASSERT_TRUE(planWhenReady(*plain, pose(0, 0, 0), pose(2.5, 0, 0), plan));
  double top = -1e9;
  for (const auto& p : plan) top = std::max(top, p.pose.position.y);
  EXPECT_LT(top, 0.5) << "off by default: the costmap's wall is not seen";

  pnh.setParam("ThresholdPlanner6/use_costmap_obstacles", true);
  auto with = loader().createInstance("nbv_planner/ThresholdPlanner");
  with->initialize("ThresholdPlanner6", &costmap);
  ASSERT_TRUE(planWhenReady(*with, pose(0, 0, 0), pose(2.5, 0, 0), plan));
  top = -1e9;
  for (const auto& p : plan) top = std::max(top, p.pose.position.y);
  EXPECT_GT(top, 1.0) << "the plan goes round the costmap's wall";
}
#endif

TEST(Plugin, PlansOnAFullOctomapAndPublishesForRviz) {
  ros::NodeHandle nh;
  ros::Publisher map_pub = octomapMessage(nbv_planner_test::wallSceneData(), false).advertise(nh, "octomap_full", 1, true);
  map_pub.publish(octomapMessage(nbv_planner_test::wallSceneData(), false));
  auto nbv = make("nbv_planner/NBVPlanner", "NBVPlanner2");
  // rviz, listening before the planner plans: the topics only a viewer
  // needs are built only while someone listens.
  const std::string ns = ros::this_node::getName() + "/NBVPlanner2/";
  std::vector<ros::Subscriber> viewer;
  for (const char* topic : {"hypothesis_1", "hypothesis_2", "nbv_segment", "candidates", "rrt", "cells"}) {
    viewer.push_back(nh.subscribe(ns + topic, 1, ignoreMessage));
  }
  ros::Duration(0.5).sleep();
  std::vector<geometry_msgs::PoseStamped> plan;
  ASSERT_TRUE(planWhenReady(*nbv, pose(0, 0, 0), pose(5, 0, 0), plan));
  ASSERT_GT(plan.size(), 2u);
  for (const auto& p : plan) {
    EXPECT_EQ(p.header.frame_id, "map");
    // Collision-free: no pose within the robot's radius of the wall at x ≈ 3.1, |y| ≤ 1.
    double dx = std::max(0.0, std::fabs(p.pose.position.x - 3.25) - 0.25);
    double dy = std::max(0.0, std::fabs(p.pose.position.y) - 1.0);
    EXPECT_GT(std::hypot(dx, dy), 0.3) << p.pose.position.x << ", " << p.pose.position.y;
  }
  EXPECT_NEAR(plan.front().pose.position.x, 0.0, 1e-6);
  // Every rviz topic carries data.
  auto wait = ros::Duration(5.0);
  auto path = ros::topic::waitForMessage<nav_msgs::Path>(ns + "plan", wait);
  ASSERT_TRUE(path);
  EXPECT_EQ(path->poses.size(), plan.size());
  auto h1 = ros::topic::waitForMessage<nav_msgs::Path>(ns + "hypothesis_1", wait);
  ASSERT_TRUE(h1);
  EXPECT_FALSE(h1->poses.empty());
  auto h2 = ros::topic::waitForMessage<nav_msgs::Path>(ns + "hypothesis_2", wait);
  ASSERT_TRUE(h2);
  EXPECT_FALSE(h2->poses.empty()) << "a wall with unknown space behind gives two hypotheses";
  auto cands = ros::topic::waitForMessage<visualization_msgs::MarkerArray>(ns + "candidates", wait);
  ASSERT_TRUE(cands);
  ASSERT_GE(cands->markers.size(), 2u);
  EXPECT_GT(cands->markers[1].points.size(), 10u);
  auto nbv_pose = ros::topic::waitForMessage<geometry_msgs::PoseStamped>(ns + "nbv_pose", wait);
  ASSERT_TRUE(nbv_pose);
  EXPECT_EQ(nbv_pose->header.frame_id, "map");
  auto rrt = ros::topic::waitForMessage<visualization_msgs::Marker>(ns + "rrt", wait);
  ASSERT_TRUE(rrt);
  EXPECT_GT(rrt->points.size(), 10u);
  // The classified grid, cell for cell where the scene has it: free at the
  // start, the wall an obstacle, unknown space behind it.
  auto cells = ros::topic::waitForMessage<nav_msgs::OccupancyGrid>(ns + "cells", wait);
  ASSERT_TRUE(cells);
  ASSERT_EQ(cells->data.size(), static_cast<size_t>(cells->info.width) * cells->info.height);
  EXPECT_EQ(cells->header.frame_id, "map");
  auto cell = [&](double x, double y) {
    const auto& i = cells->info;
    int ix = static_cast<int>(std::floor((x - i.origin.position.x) / i.resolution));
    int iy = static_cast<int>(std::floor((y - i.origin.position.y) / i.resolution));
    EXPECT_TRUE(ix >= 0 && iy >= 0 && ix < static_cast<int>(i.width) && iy < static_cast<int>(i.height)) << x << ", " << y;
    return static_cast<int>(cells->data[iy * i.width + ix]);
  };
  EXPECT_EQ(cell(0.0, 0.0), 0);
  EXPECT_EQ(cell(3.1, 0.0), 100);
  EXPECT_NE(std::find(cells->data.begin(), cells->data.end(), -1), cells->data.end());
  auto stage = ros::topic::waitForMessage<std_msgs::String>(ns + "stage", wait);
  ASSERT_TRUE(stage);
  EXPECT_EQ(stage->data.rfind("Stage 1: two hypotheses", 0), 0u) << stage->data;
  // Nobody listening: the plan and the decision are published, the cells
  // and the trees are not even built.
  auto unseen = make("nbv_planner/NBVPlanner", "NBVPlanner7");
  ASSERT_TRUE(planWhenReady(*unseen, pose(0, 0, 0), pose(5, 0, 0), plan));
  const std::string ns7 = ros::this_node::getName() + "/NBVPlanner7/";
  EXPECT_TRUE(ros::topic::waitForMessage<nav_msgs::Path>(ns7 + "plan", wait));
  auto outcome = ros::topic::waitForMessage<std_msgs::String>(ns7 + "outcome", wait);
  ASSERT_TRUE(outcome);
  // What the call cost, for programs that watch the planner's load.
  for (const char* key : {"\"core_ms\": ", "\"publish_ms\": ", "\"call_ms\": "}) {
    EXPECT_NE(outcome->data.find(key), std::string::npos) << key << " in " << outcome->data;
  }
  EXPECT_FALSE(ros::topic::waitForMessage<nav_msgs::OccupancyGrid>(ns7 + "cells", ros::Duration(1.0)));
  EXPECT_FALSE(ros::topic::waitForMessage<visualization_msgs::Marker>(ns7 + "rrt", ros::Duration(1.0)));
}

TEST(Plugin, BadInputFailsCleanly) {
  ros::NodeHandle nh;
  auto base = make("nbv_planner/ThresholdPlanner", "ThresholdPlanner3");
  std::vector<geometry_msgs::PoseStamped> plan;
  // No map yet.
  EXPECT_FALSE(base->makePlan(pose(0, 0, 0), pose(2, 0, 0), plan));
  // A binary map is refused.
  ros::Publisher pub = octomapMessage("", true).advertise(nh, "octomap_full", 1, true);
  pub.publish(octomapMessage(nbv_planner_test::wallSceneData(), true));
  ros::Duration(0.5).sleep();
  EXPECT_FALSE(base->makePlan(pose(0, 0, 0), pose(2, 0, 0), plan));
  // Then a good map: plans.
  pub.publish(octomapMessage(nbv_planner_test::wallSceneData(), false));
  ASSERT_TRUE(planWhenReady(*base, pose(0, 0, 0), pose(2, 0, 0), plan));
  // A NaN pose, a goal off the map, a goal inside the wall, a frame without a transform.
  double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(base->makePlan(pose(nan, 0, 0), pose(2, 0, 0), plan));
  EXPECT_TRUE(plan.empty());
  EXPECT_FALSE(base->makePlan(pose(0, 0, 0), pose(500, 0, 0), plan));
  EXPECT_FALSE(base->makePlan(pose(0, 0, 0), pose(3.2, 0, 0), plan));
  EXPECT_FALSE(base->makePlan(pose(0, 0, 0), pose(2, 0, 0, "odom"), plan));
  // Still alive and planning.
  EXPECT_TRUE(base->makePlan(pose(0, 0, 0), pose(2, 0, 0), plan));
}

// Everything that touches the plugin from another thread, at once, for a
// while: move_base's planner thread planning, a reconfiguration client,
// ~make_plan queries and new maps on the spinner threads. Run by `make
// test` as built, and again built with ThreadSanitizer (its own stage),
// which must report nothing. Then the order that matters: a map received
// after a reconfiguration is the one the next plan is made on.
TEST(Plugin, PlansReconfiguresServesAndTakesMapsAtOnce) {
  ros::NodeHandle nh, pnh("~");
  const std::string wall = nbv_planner_test::wallSceneData();
  const std::string open = nbv_planner_test::openSceneData();
  ros::Publisher pub = octomapMessage(wall, false).advertise(nh, "octomap_full", 1, true);
  pub.publish(octomapMessage(wall, false));
  auto planner = make("nbv_planner/NBVPlanner", "NBVPlannerStress");
  const std::string ns = pnh.getNamespace() + "/NBVPlannerStress";
  std::vector<geometry_msgs::PoseStamped> plan;
  ASSERT_TRUE(planWhenReady(*planner, pose(0, 0, 0), pose(5, 0, 0), plan));
  std::atomic<bool> stop{false};
  std::atomic<int> plans{0}, queries{0}, reconfigures{0}, maps{0};
  std::thread planning([&] {
    std::vector<geometry_msgs::PoseStamped> p;
    for (int k = 0; !stop; ++k) plans += planner->makePlan(pose(0, 0, 0), pose(5, 0.25 * (k % 3), 0), p);
  });
  std::thread reconfiguring([&] {
    for (int k = 0; !stop; ++k) {
      dynamic_reconfigure::Reconfigure srv;
      dynamic_reconfigure::DoubleParameter alpha;
      alpha.name = "alpha";
      alpha.value = k % 2 ? 0.4 : 0.6;
      srv.request.config.doubles.push_back(alpha);
      reconfigures += ros::service::call(ns + "/set_parameters", srv);
      ros::Duration(0.05).sleep();
    }
  });
  std::thread querying([&] {
    while (!stop) {
      nav_msgs::GetPlan srv;
      srv.request.start = pose(0, 0, 0);
      srv.request.goal = pose(4, -0.5, 0);
      queries += ros::service::call(ns + "/make_plan", srv) && !srv.response.plan.poses.empty();
    }
  });
  std::thread mapping([&] {
    for (int k = 0; !stop; ++k) {
      pub.publish(octomapMessage(k % 2 ? open : wall, false));
      ++maps;
      ros::Duration(0.05).sleep();
    }
  });
  ros::WallDuration(6.0).sleep();
  stop = true;
  for (auto* t : {&planning, &reconfiguring, &querying, &mapping}) t->join();
  EXPECT_GT(plans.load(), 10);
  EXPECT_GT(queries.load(), 10);
  EXPECT_GT(reconfigures.load(), 10);
  EXPECT_GT(maps.load(), 10);
  // A reconfiguration, then a map: the next plan is made on that map. The
  // wall scene's plan goes round the wall (|y| > 1 m somewhere); the open
  // scene's runs straight.
  auto widest = [&](const std::vector<geometry_msgs::PoseStamped>& p) {
    double w = 0.0;
    for (const auto& q : p) w = std::max(w, std::fabs(q.pose.position.y));
    return w;
  };
  for (int round = 0; round < 4; ++round) {
    const bool walled = round % 2 == 0;
    dynamic_reconfigure::Reconfigure srv;
    dynamic_reconfigure::DoubleParameter alpha;
    alpha.name = "alpha";
    alpha.value = walled ? 0.45 : 0.55;
    srv.request.config.doubles.push_back(alpha);
    ASSERT_TRUE(ros::service::call(ns + "/set_parameters", srv));
    pub.publish(octomapMessage(walled ? wall : open, false));
    ros::Duration(0.5).sleep();
    ASSERT_TRUE(planner->makePlan(pose(0, 0, 0), pose(5, 0, 0), plan));
    if (walled) {
      EXPECT_GT(widest(plan), 1.0) << "round " << round << ": the plan should go round the wall";
    } else {
      EXPECT_LT(widest(plan), 0.5) << "round " << round << ": the plan should run straight";
    }
  }
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "nbv_plugin_test");
  ros::AsyncSpinner spinner(2);  // map callbacks on spinner threads, as in move_base
  spinner.start();
  int rc = RUN_ALL_TESTS();
  spinner.stop();
  return rc;
}
