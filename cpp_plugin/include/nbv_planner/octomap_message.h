// octomap_msgs/Octomap without octomap_msgs: Debian ships no octomap_msgs,
// so the plugin and the mapping node (de)serialise the message themselves
// and move it through topic_tools::ShapeShifter under the real type name
// and MD5 sum. A node built this way talks to octomap_server and to any
// node built against the real octomap_msgs.
#ifndef NBV_PLANNER_OCTOMAP_MESSAGE_H
#define NBV_PLANNER_OCTOMAP_MESSAGE_H

#include <ros/ros.h>
#include <topic_tools/shape_shifter.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace nbv_planner {

constexpr const char* kOctomapType = "octomap_msgs/Octomap";
constexpr const char* kOctomapMd5 = "9a45536b45c5e409cd49f04bb2d9999f";
constexpr const char* kOctomapDefinition =
    "# A 3D map in binary format, as Octree\n"
    "Header header\n"
    "bool binary\n"
    "string id\n"
    "float64 resolution\n"
    "int8[] data\n"
    "\n"
    "================================================================================\n"
    "MSG: std_msgs/Header\n"
    "uint32 seq\n"
    "time stamp\n"
    "string frame_id\n";

/// The fields of an octomap_msgs/Octomap; `data` points into the buffer
/// given to decodeOctomap().
struct OctomapFields {
  uint32_t seq = 0;
  ros::Time stamp;
  std::string frame_id;
  bool binary = false;
  std::string id;
  double resolution = 0.0;
  const uint8_t* data = nullptr;
  size_t size = 0;
};

namespace detail {
template <class T>
inline bool take(const std::vector<uint8_t>& b, size_t& pos, T& out) {
  if (pos + sizeof(T) > b.size()) return false;
  std::memcpy(&out, b.data() + pos, sizeof(T));
  pos += sizeof(T);
  return true;
}
inline bool takeString(const std::vector<uint8_t>& b, size_t& pos, std::string& out) {
  uint32_t n = 0;
  if (!take(b, pos, n) || pos + n > b.size()) return false;
  out.assign(reinterpret_cast<const char*>(b.data() + pos), n);
  pos += n;
  return true;
}
template <class T>
inline void put(std::vector<uint8_t>& b, const T& v) {
  const uint8_t* p = reinterpret_cast<const uint8_t*>(&v);
  b.insert(b.end(), p, p + sizeof(T));
}
inline void putBytes(std::vector<uint8_t>& b, const void* data, size_t n) {
  put(b, static_cast<uint32_t>(n));
  const uint8_t* p = static_cast<const uint8_t*>(data);
  b.insert(b.end(), p, p + n);
}
}  // namespace detail

/// Decodes a message of type octomap_msgs/Octomap; false when it is
/// another type or malformed.
inline bool decodeOctomap(const topic_tools::ShapeShifter& msg, std::vector<uint8_t>& buffer, OctomapFields& out) {
  if (msg.getDataType() != kOctomapType) return false;
  buffer.resize(msg.size());
  ros::serialization::OStream stream(buffer.data(), static_cast<uint32_t>(buffer.size()));
  msg.write(stream);
  size_t pos = 0;
  uint32_t sec = 0, nsec = 0, n = 0;
  uint8_t binary = 0;
  using detail::take;
  if (!take(buffer, pos, out.seq) || !take(buffer, pos, sec) || !take(buffer, pos, nsec) ||
      !detail::takeString(buffer, pos, out.frame_id) || !take(buffer, pos, binary) ||
      !detail::takeString(buffer, pos, out.id) || !take(buffer, pos, out.resolution) || !take(buffer, pos, n) ||
      pos + n != buffer.size())
    return false;
  out.stamp = ros::Time(sec, nsec);
  out.binary = binary != 0;
  out.data = buffer.data() + pos;
  out.size = n;
  return true;
}

/// Encodes an octomap_msgs/Octomap.
inline topic_tools::ShapeShifter encodeOctomap(const std::string& frame_id, uint32_t seq, const ros::Time& stamp,
                                               bool binary, const std::string& id, double resolution,
                                               const uint8_t* data, size_t size) {
  std::vector<uint8_t> b;
  detail::put(b, seq);
  detail::put(b, stamp.sec);
  detail::put(b, stamp.nsec);
  detail::putBytes(b, frame_id.data(), frame_id.size());
  detail::put(b, static_cast<uint8_t>(binary ? 1 : 0));
  detail::putBytes(b, id.data(), id.size());
  detail::put(b, resolution);
  detail::putBytes(b, data, size);
  topic_tools::ShapeShifter s;
  s.morph(kOctomapMd5, kOctomapType, kOctomapDefinition, "");
  ros::serialization::IStream stream(b.data(), static_cast<uint32_t>(b.size()));
  s.read(stream);
  return s;
}

}  // namespace nbv_planner

#endif  // NBV_PLANNER_OCTOMAP_MESSAGE_H
