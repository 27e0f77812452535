// See planner_shim.h: the planner's parameters, from the parameter server
// and from dynamic_reconfigure, as one set the core checks.
#include <nbv_planner/planner_shim.h>

#include "shim_common.h"

#include <dynamic_reconfigure/ConfigDescription.h>
#include <std_msgs/String.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>

namespace nbv_planner {

namespace {

// Sets parameter `name` of `set` from a parameter-server value, by the
// value's own type: the core refuses a type that does not fit the field
// (and says so when the set is resolved).
void setFromXmlRpc(NbvParamSet* set, const char* name, const XmlRpc::XmlRpcValue& v) {
  auto& value = const_cast<XmlRpc::XmlRpcValue&>(v);
  switch (v.getType()) {
    case XmlRpc::XmlRpcValue::TypeInt:
      nbv_param_set_integer(set, name, static_cast<int>(value));
      break;
    case XmlRpc::XmlRpcValue::TypeDouble:
      nbv_param_set_number(set, name, static_cast<double>(value));
      break;
    case XmlRpc::XmlRpcValue::TypeBoolean:
      nbv_param_set_boolean(set, name, static_cast<bool>(value));
      break;
    case XmlRpc::XmlRpcValue::TypeString:
      nbv_param_set_string(set, name, static_cast<std::string>(value).c_str());
      break;
    default:
      // An array or a struct: no parameter takes one; the core says so.
      nbv_param_set_string(set, name, v.toXml().c_str());
  }
}

// The value parameter `index` has in `set` (resolved).
NbvParamValue valueOf(const NbvParamSet* set, size_t index) {
  NbvParamValue v{};
  nbv_param_set_value(set, index, &v);
  return v;
}

}  // namespace

std::string PlannerShim::readParams(const ros::NodeHandle& nh) {
  // Every parameter the core has (its list, so a new one is settable from
  // ROS without being listed here), by name and type, checked together:
  // a value is refused (and reported by name, with why) only if it is out
  // of range given all the others; it then keeps its default and every
  // other value applies.
  ParamSetPtr set(nbv_param_set_new(), nbv_param_set_free);
  bool budget = false;
  const size_t count = nbv_param_count();
  for (size_t i = 0; i < count; ++i) {
    NbvParamInfo info{};
    if (nbv_param_info(i, &info) != NBV_STATUS_OK) continue;
    XmlRpc::XmlRpcValue v;
    if (!nh.getParam(info.name, v)) continue;
    setFromXmlRpc(set.get(), info.name, v);
    budget |= std::strcmp(info.name, "time_budget_ms") == 0;
  }
  // In move_base and MBF every call is bounded by default (the core's
  // own default, for reproducible experiments, is no budget).
  if (!budget) nbv_param_set_number(set.get(), "time_budget_ms", nbv_plugin_time_budget_ms());
  const size_t problems = nbv_param_set_resolve(set.get());
  for (size_t i = 0; i < problems; ++i) {
    const char* name = nullptr;
    const char* reason = nullptr;
    nbv_param_set_problem(set.get(), i, &name, &reason);
    ROS_ERROR("%s: parameter %s/%s refused (%s); using the default", class_name_.c_str(), nh.getNamespace().c_str(),
              name, reason);
  }
  applied_ = std::move(set);
  updateBudget();
  return nbv_param_set_toml(applied_.get());
}

NbvGridSettings PlannerShim::readGrid(const ros::NodeHandle& nh) const {
  NbvGridSettings grid = nbv_grid_defaults();
  const size_t count = nbv_grid_setting_count();
  for (size_t i = 0; i < count; ++i) {
    NbvGridSettingInfo info{};
    double v = 0.0;
    if (nbv_grid_setting_info(i, &info) == NBV_STATUS_OK && nh.getParam(info.name, v)) {
      nbv_grid_settings_set(&grid, info.name, v);
    }
  }
  if (nbv_grid_check(grid) != NBV_STATUS_OK) {
    ROS_ERROR("%s: grid parameters refused (%s); using the defaults", class_name_.c_str(), lastError());
    grid = nbv_grid_defaults();
  }
  return grid;
}

namespace {

// The grid setting called `name`, if there is one.
bool gridSetting(const std::string& name, NbvGridSettingInfo* info) {
  const size_t count = nbv_grid_setting_count();
  for (size_t i = 0; i < count; ++i) {
    if (nbv_grid_setting_info(i, info) == NBV_STATUS_OK && name == info->name) return true;
  }
  return false;
}

}  // namespace

void PlannerShim::updateBudget() {
  const size_t count = nbv_param_count();
  for (size_t i = 0; i < count; ++i) {
    NbvParamInfo info{};
    if (nbv_param_info(i, &info) == NBV_STATUS_OK && std::strcmp(info.name, "time_budget_ms") == 0) {
      time_budget_ms_ = valueOf(applied_.get(), i).number;
    }
  }
}

namespace {

// A parameter's name for dynamic_reconfigure: the parameter server's with
// the table's '/' as "__" (camera/range_m -> camera__range_m), since
// reconfigure names are plain identifiers.
std::string reconfigureName(const std::string& name) {
  std::string out = name;
  auto slash = out.find('/');
  if (slash != std::string::npos) out.replace(slash, 1, "__");
  return out;
}

}  // namespace

namespace {

// How a parameter travels through dynamic_reconfigure and back to the
// parameter server: as its own kind, except an integer without a range
// (the seed, any 64-bit value), which goes as decimal text because
// dynamic_reconfigure's and XmlRpc's integers are 32-bit.
NbvParamKind reconfigureKind(const NbvParamInfo& info) {
  return info.kind == NBV_PARAM_KIND_INTEGER && !std::isfinite(info.max) ? NBV_PARAM_KIND_STRING : info.kind;
}

}  // namespace

dynamic_reconfigure::Config PlannerShim::currentConfig() const {
  dynamic_reconfigure::Config c;
  const size_t count = nbv_param_count();
  for (size_t i = 0; i < count; ++i) {
    NbvParamInfo info{};
    if (nbv_param_info(i, &info) != NBV_STATUS_OK) continue;
    const NbvParamValue v = valueOf(applied_.get(), i);
    const std::string name = reconfigureName(info.name);
    switch (reconfigureKind(info)) {
      case NBV_PARAM_KIND_INTEGER: {
        dynamic_reconfigure::IntParameter p;
        p.name = name;
        p.value = static_cast<int>(std::min<int64_t>(v.integer, std::numeric_limits<int>::max()));
        c.ints.push_back(p);
        break;
      }
      case NBV_PARAM_KIND_BOOLEAN: {
        dynamic_reconfigure::BoolParameter p;
        p.name = name;
        p.value = v.boolean;
        c.bools.push_back(p);
        break;
      }
      case NBV_PARAM_KIND_STRING: {
        dynamic_reconfigure::StrParameter p;
        p.name = name;
        p.value = v.text;
        c.strs.push_back(p);
        break;
      }
      default: {
        dynamic_reconfigure::DoubleParameter p;
        p.name = name;
        p.value = v.number;
        c.doubles.push_back(p);
      }
    }
  }
  // The grid settings, after the planner's parameters (all numbers).
  const size_t grid_count = nbv_grid_setting_count();
  for (size_t i = 0; i < grid_count; ++i) {
    NbvGridSettingInfo info{};
    if (nbv_grid_setting_info(i, &info) != NBV_STATUS_OK) continue;
    dynamic_reconfigure::DoubleParameter p;
    p.name = info.name;
    p.value = nbv_grid_settings_get(&grid_, info.name);
    c.doubles.push_back(p);
  }
  dynamic_reconfigure::GroupState g;
  g.name = "Default";
  g.state = true;
  g.id = 0;
  g.parent = 0;
  c.groups.push_back(g);
  return c;
}

void PlannerShim::advertiseReconfigure(ros::NodeHandle& pnh) {
  // The description rqt_reconfigure draws: one group of every parameter,
  // with the core's defaults and the core's ranges as the sliders' ends (a
  // range set by another parameter spans that one's widest; the core still
  // checks the value against it and refuses one outside).
  dynamic_reconfigure::ConfigDescription d;
  dynamic_reconfigure::Group group;
  group.name = "Default";
  group.type = "";
  group.id = 0;
  group.parent = 0;
  const size_t count = nbv_param_count();
  for (size_t i = 0; i < count; ++i) {
    NbvParamInfo info{};
    if (nbv_param_info(i, &info) != NBV_STATUS_OK) continue;
    dynamic_reconfigure::ParamDescription p;
    p.name = reconfigureName(info.name);
    const NbvParamKind kind = reconfigureKind(info);
    p.type = kind == NBV_PARAM_KIND_INTEGER   ? "int"
             : kind == NBV_PARAM_KIND_BOOLEAN ? "bool"
             : kind == NBV_PARAM_KIND_STRING  ? "str"
                                              : "double";
    p.level = 0;
    p.description = std::string(info.doc) + " Default " + info.default_toml +
                    (info.range[0] != '\0' ? std::string(", range ") + info.range : std::string()) + ".";
    p.edit_method = "";
    group.parameters.push_back(p);
  }
  const size_t grid_count = nbv_grid_setting_count();
  for (size_t i = 0; i < grid_count; ++i) {
    NbvGridSettingInfo info{};
    if (nbv_grid_setting_info(i, &info) != NBV_STATUS_OK) continue;
    dynamic_reconfigure::ParamDescription p;
    p.name = info.name;
    p.type = "double";
    p.level = 0;
    std::ostringstream doc;
    doc << info.doc << " Grid setting; default " << info.default_value << ".";
    p.description = doc.str();
    p.edit_method = "";
    group.parameters.push_back(p);
  }
  d.groups.push_back(group);
  d.dflt = currentConfig();
  d.min = d.dflt;
  d.max = d.dflt;
  auto bound = [](const std::string& name, bool upper) {
    NbvGridSettingInfo grid{};
    if (gridSetting(name, &grid)) return upper ? grid.max : grid.min;
    const size_t n = nbv_param_count();
    for (size_t i = 0; i < n; ++i) {
      NbvParamInfo info{};
      if (nbv_param_info(i, &info) == NBV_STATUS_OK && reconfigureName(info.name) == name) {
        return upper ? info.max : info.min;
      }
    }
    return std::numeric_limits<double>::quiet_NaN();
  };
  const double int_max = std::numeric_limits<int>::max();
  for (auto* c : {&d.min, &d.max}) {
    const bool upper = c == &d.max;
    for (auto& v : c->ints) {
      const double b = bound(v.name, upper);
      // dynamic_reconfigure's integers are 32-bit.
      v.value = std::isfinite(b) ? static_cast<int>(std::max(-int_max, std::min(b, int_max))) : (upper ? int_max : 0);
    }
    for (auto& v : c->doubles) {
      const double b = bound(v.name, upper);
      v.value = std::isfinite(b) ? b : (upper ? 1.0 : -1.0) * std::numeric_limits<double>::max();
    }
  }
  for (auto& v : d.min.bools) v.value = false;
  for (auto& v : d.max.bools) v.value = true;
  for (auto& v : d.min.strs) v.value = "";
  for (auto& v : d.max.strs) v.value = "";
  descriptions_pub_ = pnh.advertise<dynamic_reconfigure::ConfigDescription>("parameter_descriptions", 1, true);
  updates_pub_ = pnh.advertise<dynamic_reconfigure::Config>("parameter_updates", 1, true);
  descriptions_pub_.publish(d);
  updates_pub_.publish(currentConfig());
  reconfigure_srv_ = pnh.advertiseService("set_parameters", &PlannerShim::onReconfigure, this);
}

bool PlannerShim::onReconfigure(dynamic_reconfigure::Reconfigure::Request& req,
                                dynamic_reconfigure::Reconfigure::Response& res) {
  std::lock_guard<std::mutex> lock(reconfigure_mutex_);
  // The request on top of what is applied, checked as a whole like the
  // ROS parameters; a change that the core refuses changes nothing.
  ParamSetPtr next(nbv_param_set_clone(applied_.get()), nbv_param_set_free);
  NbvGridSettings next_grid = grid_;
  std::vector<std::string> asked, asked_grid;
  auto add = [&](const std::string& name, const XmlRpc::XmlRpcValue& v) {
    NbvGridSettingInfo grid{};
    if (gridSetting(name, &grid)) {
      auto& value = const_cast<XmlRpc::XmlRpcValue&>(v);
      const double x = v.getType() == XmlRpc::XmlRpcValue::TypeDouble ? static_cast<double>(value)
                       : v.getType() == XmlRpc::XmlRpcValue::TypeInt  ? static_cast<int>(value)
                                                                       : std::numeric_limits<double>::quiet_NaN();
      nbv_grid_settings_set(&next_grid, grid.name, x);
      asked_grid.push_back(grid.name);
      return;
    }
    const size_t count = nbv_param_count();
    for (size_t i = 0; i < count; ++i) {
      NbvParamInfo info{};
      if (nbv_param_info(i, &info) != NBV_STATUS_OK || reconfigureName(info.name) != name) continue;
      setFromXmlRpc(next.get(), info.name, v);
      asked.push_back(info.name);
      return;
    }
    ROS_ERROR("%s: reconfigure: no parameter %s", class_name_.c_str(), name.c_str());
  };
  for (const auto& p : req.config.doubles) add(p.name, XmlRpc::XmlRpcValue(p.value));
  for (const auto& p : req.config.ints) add(p.name, XmlRpc::XmlRpcValue(p.value));
  for (const auto& p : req.config.bools) add(p.name, XmlRpc::XmlRpcValue(static_cast<bool>(p.value)));
  for (const auto& p : req.config.strs) add(p.name, XmlRpc::XmlRpcValue(p.value));
  const size_t before = nbv_param_set_resolve(applied_.get());
  const size_t problems = nbv_param_set_resolve(next.get());
  std::string refused;
  for (size_t i = 0; i < problems; ++i) {
    const char* name = nullptr;
    const char* reason = nullptr;
    nbv_param_set_problem(next.get(), i, &name, &reason);
    const bool requested = std::find(asked.begin(), asked.end(), name) != asked.end();
    if (requested || problems > before) refused += std::string(refused.empty() ? "" : "; ") + name + ": " + reason;
  }
  if (nbv_grid_check(next_grid) != NBV_STATUS_OK) {
    refused += std::string(refused.empty() ? "" : "; ") + lastError();
  }
  const bool changed = std::strcmp(nbv_param_set_toml(next.get()), nbv_param_set_toml(applied_.get())) != 0 ||
                       std::memcmp(&next_grid, &grid_, sizeof grid_) != 0;
  if (!refused.empty()) {
    ROS_ERROR("%s: reconfigure refused (%s); the parameters stay as they were", class_name_.c_str(), refused.c_str());
  } else if (changed) {
    std::shared_ptr<NbvPlannerHandle> fresh(nbv_planner_new_from_set(kind_, next.get()), nbv_planner_free);
    if (!fresh) {
      ROS_ERROR("%s: reconfigure refused (%s); the parameters stay as they were", class_name_.c_str(), lastError());
    } else {
      nbv_planner_set_grid(fresh.get(), next_grid);
      if (cancellable_) nbv_planner_set_cancellable(fresh.get(), true);
      {
        // The latest map, so that the next call plans at once; the swap
        // under the same lock as onMap, so no map falls between them.
        std::lock_guard<std::mutex> map_lock(service_mutex_);
        if (latest_map_) setLatestMap(fresh.get());
        NbvPlannerHandle* service = nbv_planner_new_from_set(kind_, next.get());
        if (service) {
          nbv_planner_set_grid(service, next_grid);
          nbv_planner_free(service_handle_);
          service_handle_ = service;
          map_pending_ = static_cast<bool>(latest_map_);
        }
        std::atomic_store(&handle_, fresh);
      }
      applied_ = std::move(next);
      grid_ = next_grid;
      updateBudget();
      // Accepted values go back to the parameter server, as
      // dynamic_reconfigure's own servers do: a restart keeps them.
      const size_t count = nbv_param_count();
      for (size_t i = 0; i < count; ++i) {
        NbvParamInfo info{};
        if (nbv_param_info(i, &info) != NBV_STATUS_OK) continue;
        if (std::find(asked.begin(), asked.end(), info.name) == asked.end()) continue;
        const NbvParamValue v = valueOf(applied_.get(), i);
        switch (reconfigureKind(info)) {
          case NBV_PARAM_KIND_INTEGER:
            pnh_.setParam(info.name, static_cast<int>(v.integer));
            break;
          case NBV_PARAM_KIND_BOOLEAN:
            pnh_.setParam(info.name, v.boolean);
            break;
          case NBV_PARAM_KIND_STRING:
            pnh_.setParam(info.name, std::string(v.text));
            break;
          default:
            pnh_.setParam(info.name, v.number);
        }
      }
      for (const auto& name : asked_grid) pnh_.setParam(name, nbv_grid_settings_get(&grid_, name.c_str()));
      last_stage_ = -1;
      std_msgs::String p;
      p.data = nbv_param_set_toml(applied_.get());
      params_pub_.publish(p);
      ROS_INFO("%s: reconfigured; the next call starts a fresh Stage 1", class_name_.c_str());
    }
  }
  res.config = currentConfig();
  updates_pub_.publish(res.config);
  return true;
}

}  // namespace nbv_planner
