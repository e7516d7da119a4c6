#pragma once
// Reading one YAML mapping of a legslam config: known keys by type and range, the rest rejected, every error
// naming "file: config key 'a.b.c'" and what was expected. Internal to config_loader.cpp.
#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <set>
#include <string>
#include <type_traits>

#include "legslam/core/error.hpp"
#include "legslam/core/math/pose3.hpp"

namespace legslam::io::detail {

/// Walks one YAML mapping, reading known keys and rejecting the rest; errors name "file: key.path".
class Section {
 public:
  Section(const YAML::Node& node, std::string source, std::string path)
      : node_(node), source_(std::move(source)), path_(std::move(path)) {
    if (node_ && !node_.IsNull() && !node_.IsMap()) fail("", "expected a mapping");
  }

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw Error(source_ + ": config key '" + join(key) + "': " + what);
  }

  std::string join(const std::string& key) const { return path_.empty() ? key : (key.empty() ? path_ : path_ + "." + key); }

  Section child(const std::string& key) {
    seen_.insert(key);
    return Section(node_ ? node_[key] : YAML::Node(), source_, join(key));
  }

  template <typename T>
  void get(const std::string& key, T& value) {
    seen_.insert(key);
    if (!node_ || !node_[key]) return;
    if constexpr (std::is_same_v<T, std::string>) {
      if (node_[key].IsNull()) {  // `gnss:` or --set topics.gnss= : no topic
        value.clear();
        return;
      }
    }
    try {
      value = node_[key].as<T>();
    } catch (const YAML::Exception&) {
      fail(key, std::string("expected ") + typeName<T>());
    }
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(value)) fail(key, "expected a finite number");
    }
  }

  void getPositive(const std::string& key, double& value) {
    get(key, value);
    if (!(value > 0)) fail(key, "expected a positive number, got " + std::to_string(value));
  }
  void getNonNegative(const std::string& key, double& value) {
    get(key, value);
    if (value < 0) fail(key, "expected a number >= 0, got " + std::to_string(value));
  }
  void getPositiveInt(const std::string& key, int& value) {
    get(key, value);
    if (value <= 0) fail(key, "expected a positive integer, got " + std::to_string(value));
  }
  void getNonNegativeInt(const std::string& key, int& value) {
    get(key, value);
    if (value < 0) fail(key, "expected an integer >= 0, got " + std::to_string(value));
  }
  void getProbability(const std::string& key, double& value) {
    get(key, value);
    if (value < 0 || value > 1) fail(key, "expected a number in [0, 1]");
  }

  template <int N>
  /// `uncoupled_ok`: a coupling's sigmas, where `.inf` leaves that axis uncoupled.
  void getVector(const std::string& key, Eigen::Matrix<double, N, 1>& value, bool positive, bool uncoupled_ok = false) {
    seen_.insert(key);
    if (!node_ || !node_[key]) return;
    std::vector<double> v;
    try {
      v = node_[key].as<std::vector<double>>();
    } catch (const YAML::Exception&) {
      fail(key, "expected a list of " + std::to_string(N) + " numbers");
    }
    if (static_cast<int>(v.size()) != N) {
      fail(key, "expected a list of " + std::to_string(N) + " numbers, got " + std::to_string(v.size()));
    }
    for (int i = 0; i < N; ++i) {
      const bool uncoupled = uncoupled_ok && v[i] == std::numeric_limits<double>::infinity();
      if ((!std::isfinite(v[i]) && !uncoupled) || (positive && !(v[i] > 0))) {
        fail(key, uncoupled_ok ? "expected positive numbers (.inf: that axis uncoupled)"
                  : positive   ? "expected positive finite numbers"
                               : "expected finite numbers");
      }
      value[i] = v[i];
    }
  }

  void getPose(const std::string& key, Pose3& pose) {
    Section s = child(key);
    Eigen::Vector3d t = pose.t;
    Eigen::Vector3d rpy = rpyFromRotation(pose.R());
    s.getVector<3>("translation", t, false);
    s.getVector<3>("rpy", rpy, false);
    s.done();
    pose = Pose3(quaternionFromRpy(rpy), t);
  }

  bool has(const std::string& key) const { return node_ && node_[key]; }

  /// Every key present must have been read.
  void done() const {
    if (!node_ || !node_.IsMap()) return;
    for (const auto& kv : node_) {
      if (!kv.first.IsScalar()) fail("", "expected key names, found a key that is a list or mapping");
      const std::string key = kv.first.as<std::string>();
      if (!seen_.count(key)) fail(key, "unknown key (see docs/config.md for the schema)");
    }
  }

 private:
  template <typename T>
  static const char* typeName() {
    if constexpr (std::is_same_v<T, bool>) return "true or false";
    else if constexpr (std::is_integral_v<T>) return "an integer";
    else if constexpr (std::is_floating_point_v<T>) return "a number";
    else if constexpr (std::is_same_v<T, std::string>) return "a string";
    else return "a list of strings";
  }

  YAML::Node node_;
  std::string source_, path_;
  std::set<std::string> seen_;
};

}  // namespace legslam::io::detail
