#include "legslam/io/robot_model.hpp"

#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainfksolvervel_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/tree.hpp>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/QR>
#include <cmath>
#include <fstream>
#include <sstream>
#include <unordered_map>

#include "legslam/core/error.hpp"

namespace legslam::io {

namespace {

KDL::Frame toKdl(const urdf::Pose& p) {
  return KDL::Frame(KDL::Rotation::Quaternion(p.rotation.x, p.rotation.y, p.rotation.z, p.rotation.w),
                    KDL::Vector(p.position.x, p.position.y, p.position.z));
}

/// The KDL joint for a URDF joint: KDL moves the joint about an axis through the joint origin expressed in the
/// parent segment's frame, and the segment's tip frame is the joint origin, so that the child pose is
/// origin * motion(q) as URDF defines it.
KDL::Joint toKdl(const urdf::Joint& j) {
  const KDL::Frame origin = toKdl(j.parent_to_joint_origin_transform);
  const KDL::Vector axis = origin.M * KDL::Vector(j.axis.x, j.axis.y, j.axis.z);
  switch (j.type) {
    case urdf::Joint::REVOLUTE:
    case urdf::Joint::CONTINUOUS: return KDL::Joint(j.name, origin.p, axis, KDL::Joint::RotAxis);
    case urdf::Joint::PRISMATIC: return KDL::Joint(j.name, origin.p, axis, KDL::Joint::TransAxis);
    default: return KDL::Joint(j.name, KDL::Joint::None);  // fixed (floating/planar are not leg joints)
  }
}

void addChildren(const urdf::Link& link, KDL::Tree& tree) {
  for (const urdf::LinkSharedPtr& child : link.child_links) {
    const urdf::Joint& j = *child->parent_joint;
    tree.addSegment(KDL::Segment(child->name, toKdl(j), toKdl(j.parent_to_joint_origin_transform)), link.name);
    addChildren(*child, tree);
  }
}

std::string someNames(const std::vector<std::string>& names) {
  std::string s;
  const size_t n = std::min<size_t>(names.size(), 12);
  for (size_t i = 0; i < n; ++i) s += (i ? ", " : "") + names[i];
  if (names.size() > n) s += ", ... (" + std::to_string(names.size()) + " in all)";
  return s;
}

Pose3 toPose(const KDL::Frame& f) {
  double x, y, z, w;
  f.M.GetQuaternion(x, y, z, w);
  return Pose3(Eigen::Quaterniond(w, x, y, z), Eigen::Vector3d(f.p.x(), f.p.y(), f.p.z()));
}

}  // namespace

struct RobotModel::Impl {
  std::string source, base;
  std::vector<std::string> foot_names, joint_order, link_names;
  KDL::Tree tree;
  std::vector<KDL::Chain> chains;
  std::vector<std::vector<std::string>> leg_joints;
};

RobotModel::RobotModel(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}

RobotModel RobotModel::load(const std::string& urdf_path, const std::string& base_link,
                            const std::vector<std::string>& foot_links, const std::vector<std::string>& joint_names) {
  std::ifstream in(urdf_path);
  if (!in) throw Error(urdf_path + ": cannot open URDF file");
  std::stringstream ss;
  ss << in.rdbuf();
  return fromXml(ss.str(), urdf_path, base_link, foot_links, joint_names);
}

RobotModel RobotModel::fromXml(const std::string& xml, const std::string& source, const std::string& base_link,
                               const std::vector<std::string>& foot_links,
                               const std::vector<std::string>& joint_names) {
  if (foot_links.empty()) throw Error(source + ": no foot links given (robot.foot_links)");
  const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDF(xml);
  if (!urdf || !urdf->getRoot()) throw Error(source + ": not a valid URDF robot description");
  auto impl = std::make_shared<Impl>();
  impl->source = source;
  impl->base = base_link;
  impl->foot_names = foot_links;
  for (const auto& kv : urdf->links_) impl->link_names.push_back(kv.first);
  std::vector<std::string> urdf_joints;
  for (const auto& kv : urdf->joints_) urdf_joints.push_back(kv.first);

  impl->tree = KDL::Tree(urdf->getRoot()->name);
  addChildren(*urdf->getRoot(), impl->tree);
  auto has_link = [&](const std::string& name) { return urdf->links_.count(name) > 0; };
  if (!has_link(base_link)) {
    throw Error(source + ": base link '" + base_link + "' is not in the URDF (links: " + someNames(impl->link_names) + ")");
  }
  for (const std::string& foot : foot_links) {
    if (!has_link(foot)) {
      throw Error(source + ": foot link '" + foot + "' is not in the URDF (links: " + someNames(impl->link_names) + ")");
    }
    KDL::Chain chain;
    if (!impl->tree.getChain(base_link, foot, chain)) {
      throw Error(source + ": no kinematic chain from base link '" + base_link + "' to foot link '" + foot + "'");
    }
    std::vector<std::string> names;
    for (const KDL::Segment& seg : chain.segments) {
      if (seg.getJoint().getType() != KDL::Joint::None) names.push_back(seg.getJoint().getName());
    }
    impl->chains.push_back(chain);
    impl->leg_joints.push_back(std::move(names));
  }
  for (const std::string& j : joint_names) {
    if (!urdf->getJoint(j)) {
      throw Error(source + ": joint '" + j + "' (robot.joint_names) is not in the URDF (joints: " + someNames(urdf_joints) +
                  ")");
    }
  }
  impl->joint_order = joint_names;
  return RobotModel(std::move(impl));
}

const std::vector<std::string>& RobotModel::footNames() const { return impl_->foot_names; }
const std::vector<std::vector<std::string>>& RobotModel::legJoints() const { return impl_->leg_joints; }
const std::string& RobotModel::baseLink() const { return impl_->base; }

std::vector<FootKinematics> RobotModel::feet(const JointState& js) const {
  const std::vector<std::string>& names = js.names.empty() ? impl_->joint_order : js.names;
  if (names.size() != js.position.size()) {
    throw Error("joint state at t=" + std::to_string(js.t) + ": " + std::to_string(js.position.size()) +
                " positions for " + std::to_string(names.size()) + " joint names");
  }
  std::unordered_map<std::string, size_t> index;
  index.reserve(names.size());
  for (size_t i = 0; i < names.size(); ++i) index.emplace(names[i], i);
  const bool with_velocity = js.velocity.size() == js.position.size();
  std::vector<FootKinematics> out(impl_->chains.size());
  for (size_t f = 0; f < impl_->chains.size(); ++f) {
    const std::vector<std::string>& leg = impl_->leg_joints[f];
    KDL::JntArray q(static_cast<unsigned>(leg.size())), qd(static_cast<unsigned>(leg.size()));
    bool velocity_ok = with_velocity;
    for (size_t k = 0; k < leg.size(); ++k) {
      const auto it = index.find(leg[k]);
      if (it == index.end() || !std::isfinite(js.position[it->second])) {
        throw Error("joint state at t=" + std::to_string(js.t) + ": joint '" + leg[k] + "' of foot '" +
                    impl_->foot_names[f] + "' is " + (it == index.end() ? "missing" : "not finite"));
      }
      q(k) = js.position[it->second];
      qd(k) = with_velocity ? js.velocity[it->second] : 0.0;
      if (!std::isfinite(qd(k))) velocity_ok = false;
    }
    const KDL::Chain& chain = impl_->chains[f];
    FootKinematics& fk = out[f];
    if (velocity_ok) {
      KDL::ChainFkSolverVel_recursive solver(chain);
      KDL::FrameVel fv;
      KDL::JntArrayVel qv(q, qd);
      if (solver.JntToCart(qv, fv) < 0) throw Error(impl_->source + ": KDL velocity FK failed for '" + impl_->foot_names[f] + "'");
      const KDL::Frame p = fv.GetFrame();
      const KDL::Twist tw = fv.GetTwist();
      fk.p_base = Eigen::Vector3d(p.p.x(), p.p.y(), p.p.z());
      fk.v_base = Eigen::Vector3d(tw.vel.x(), tw.vel.y(), tw.vel.z());
      fk.has_velocity = true;
    } else {
      KDL::ChainFkSolverPos_recursive solver(chain);
      KDL::Frame p;
      if (solver.JntToCart(q, p) < 0) throw Error(impl_->source + ": KDL FK failed for '" + impl_->foot_names[f] + "'");
      fk.p_base = Eigen::Vector3d(p.p.x(), p.p.y(), p.p.z());
    }
  }
  return out;
}

std::vector<Eigen::Vector3d> RobotModel::footForces(const JointState& js) const {
  const std::vector<std::string>& names = js.names.empty() ? impl_->joint_order : js.names;
  if (names.size() != js.position.size() || js.effort.size() != js.position.size()) {
    throw Error("joint state at t=" + std::to_string(js.t) + ": expected a position and an effort per joint name");
  }
  std::unordered_map<std::string, size_t> index;
  for (size_t i = 0; i < names.size(); ++i) index.emplace(names[i], i);
  std::vector<Eigen::Vector3d> out(impl_->chains.size(), Eigen::Vector3d::Constant(std::nan("")));
  for (size_t f = 0; f < impl_->chains.size(); ++f) {
    const std::vector<std::string>& leg = impl_->leg_joints[f];
    KDL::JntArray q(static_cast<unsigned>(leg.size()));
    Eigen::VectorXd tau(static_cast<int>(leg.size()));
    bool ok = true;
    for (size_t k = 0; k < leg.size() && ok; ++k) {
      const auto it = index.find(leg[k]);
      ok = it != index.end() && std::isfinite(js.position[it->second]) && std::isfinite(js.effort[it->second]);
      if (ok) {
        q(k) = js.position[it->second];
        tau[static_cast<int>(k)] = js.effort[it->second];
      }
    }
    if (!ok) continue;
    KDL::Jacobian jac(static_cast<unsigned>(leg.size()));
    if (KDL::ChainJntToJacSolver(impl_->chains[f]).JntToJac(q, jac) < 0) continue;
    // Linear rows, base frame, reference point at the foot. The joints hold the ground reaction force f
    // at the foot: tau = -J^T f, solved in the least-squares sense (legs with more than three joints).
    const Eigen::MatrixXd Jt = jac.data.topRows<3>().transpose();
    out[f] = -Jt.colPivHouseholderQr().solve(tau);
  }
  return out;
}

Pose3 RobotModel::linkPose(const std::string& link, const JointState& js) const {
  KDL::Chain chain;
  if (!impl_->tree.getChain(impl_->base, link, chain)) {
    throw Error(impl_->source + ": link '" + link + "' is not in the URDF (links: " + someNames(impl_->link_names) + ")");
  }
  std::unordered_map<std::string, double> value;
  for (size_t i = 0; i < js.names.size() && i < js.position.size(); ++i) value[js.names[i]] = js.position[i];
  KDL::JntArray q(chain.getNrOfJoints());
  unsigned k = 0;
  for (const KDL::Segment& seg : chain.segments) {
    if (seg.getJoint().getType() == KDL::Joint::None) continue;
    const auto it = value.find(seg.getJoint().getName());
    q(k++) = it == value.end() ? 0.0 : it->second;
  }
  KDL::ChainFkSolverPos_recursive solver(chain);
  KDL::Frame f;
  solver.JntToCart(q, f);
  return toPose(f);
}


LegOdometryFromJoints::LegOdometryFromJoints(RobotModel model, const KinematicOdometryConfig& config,
                                             bool use_contact_flags)
    : model_(std::move(model)),
      odometry_(config, model_.footNames().size()),
      use_flags_(use_contact_flags),
      contacts_(model_.footNames().size()) {}

void LegOdometryFromJoints::addFootContacts(const JointState& js) {
  const std::vector<std::string>& feet = model_.footNames();
  for (size_t i = 0; i < js.names.size(); ++i) {
    for (size_t f = 0; f < feet.size(); ++f) {
      if (js.names[i] != feet[f]) continue;
      FootContact c;
      if (i < js.effort.size()) c.force = js.effort[i];
      if ((use_flags_ || !std::isfinite(c.force)) && i < js.position.size()) c.flag = js.position[i] > 0.5;
      contacts_[f] = c;
    }
  }
}

std::optional<LegOdometry> LegOdometryFromJoints::addJointState(const JointState& js) {
  if (use_effort_) {
    const std::vector<Eigen::Vector3d> f = model_.footForces(js);
    for (size_t i = 0; i < f.size(); ++i) {
      FootContact c;
      c.force = f[i].z();  // NaN when the leg's efforts are missing: the detector then keeps its state
      contacts_[i] = c;
    }
  }
  std::vector<FootContact> c;
  c.reserve(contacts_.size());
  for (const auto& fc : contacts_) {
    if (!fc) return std::nullopt;
    c.push_back(*fc);
  }
  return odometry_.addFeet(js.t, model_.feet(js), c).odometry;
}

}  // namespace legslam::io
