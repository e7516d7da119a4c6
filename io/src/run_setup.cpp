#include "legslam/io/run_setup.hpp"

#include <cstdio>
#include <filesystem>

#include "legslam/core/error.hpp"
#include "legslam/io/atomic_file.hpp"
#include "legslam/io/point_cloud_files.hpp"
#include "legslam/io/trajectory_io.hpp"

namespace legslam::io {

RunInputs runInputsFor(const RunConfig& config) {
  RunInputs in;
  in.topics = config.topics;
  const EstimatorConfig& ec = config.estimator;
  if (ec.kinematic.mode == FusionMode::kOff) in.topics.leg_odometry.clear();
  const RobotConfig& robot = config.robot;
  if (robot.leg_odometry_source != "joints" || ec.kinematic.mode == FusionMode::kOff) {
    in.topics.joint_states.clear();
    in.topics.foot_contacts.clear();
    return in;
  }
  if (in.topics.joint_states.empty() || (in.topics.foot_contacts.empty() && !robot.contact_from_effort) ||
      robot.urdf.empty()) {
    throw Error(config.source +
                ": kinematic.source joints needs topics.joint_states, robot.urdf and topics.foot_contacts "
                "(or robot.contact_from_effort: true)");
  }
  KinematicOdometryConfig fk_config = robot.fk;
  fk_config.base_imu = ec.extrinsics.base_imu;
  fk_config.gravity = ec.imu.noise.gravity;
  // The estimator's bias replaces the standing start's: both removed would take the gyro bias out twice.
  if (robot.estimator_imu_bias) fk_config.start_gyro_bias = false;
  in.fk.emplace(RobotModel::load(robot.urdf, robot.base_link, robot.foot_links, robot.joint_names), fk_config,
                robot.contact_flags);
  if (robot.contact_from_effort) {
    in.fk->useJointEffort(true);
    in.topics.foot_contacts.clear();
  }
  in.topics.leg_odometry.clear();  // the controller's odometry is not used
  return in;
}

size_t writeRunOutputs(const Estimator& estimator, const Trajectory& trajectory, const RunOutputOptions& options) {
  const std::filesystem::path out(options.out_dir);
  writeTum((out / "trajectory.tum").string(), trajectory);
  writeTum((out / "trajectory_online.tum").string(), estimator.onlineTrajectory());
  writeTum((out / "keyframes.tum").string(), estimator.keyframePoses());
  const Trajectory kinematic = estimator.kinematicPoses();
  if (!kinematic.empty()) writeTum((out / "kinematic_lane.tum").string(), kinematic);
  // Every loop-closure attempt and every revisit registration, accepted or refused, with the relative pose
  // registration found.
  const auto writeAttempts = [&](const char* file, const std::vector<LoopRecord>& records) {
    writeFileAtomically((out / file).string(), [&](std::ostream& f) {
      f << "t_candidate,t_newest,candidate,newest,outcome,rmse,correction_m,gate_m,inliers,alternative_inliers,"
           "support,alternative_support,x,y,z,qx,qy,qz,qw\n";
      f.precision(15);
      for (const LoopRecord& r : records) {
        const LoopAttempt& a = r.attempt;
        const Pose3& T = a.T_candidate_newest;
        f << r.t_candidate << "," << r.t_newest << "," << a.candidate << "," << r.newest << "," << r.outcome << ","
          << a.rmse << "," << a.correction << "," << a.gate << "," << a.inliers << "," << a.alternative_inliers << ","
          << a.support << "," << a.alternative_support << ","
          << T.t.x() << "," << T.t.y() << "," << T.t.z() << "," << T.q.x() << "," << T.q.y() << "," << T.q.z() << ","
          << T.q.w() << "\n";
      }
    });
  };
  if (estimator.config().loop.enabled) writeAttempts("loops.csv", estimator.loopAttempts());
  if (estimator.config().revisit.enabled) writeAttempts("revisits.csv", estimator.revisitAttempts());
  // Per-scan diagnostics for plotting and for finding where a run went wrong.
  writeFileAtomically((out / "scans.csv").string(), [&](std::ostream& f) {
    f << "t,keyframe,matched,degenerate_directions,edge_matches,plane_matches,correction_m,process_ms,"
         "edge_features,plane_features,match_rmse,eig0,eig1,eig2,eig3,eig4,eig5,"
         "pred_x,pred_y,pred_z,pred_qx,pred_qy,pred_qz,pred_qw,match_x,match_y,match_z,match_qx,match_qy,match_qz,"
         "match_qw,sigma_rot,sigma_trans,innovation\n";
    f.precision(15);
    const auto pose = [&](const Pose3& T) {
      f << "," << T.t.x() << "," << T.t.y() << "," << T.t.z() << "," << T.q.x() << "," << T.q.y() << "," << T.q.z()
        << "," << T.q.w();
    };
    for (const ScanResult& r : estimator.scanResults()) {
      f << r.t << "," << r.keyframe << "," << r.matched << "," << r.degenerate_directions << "," << r.edge_matches
        << "," << r.plane_matches << "," << r.correction_m << "," << r.process_ms << "," << r.edge_features << ","
        << r.plane_features << "," << r.match_rmse;
      for (int i = 0; i < 6; ++i) f << "," << r.eigenvalues(i);
      pose(r.predicted);
      pose(r.match_pose);
      f << "," << r.sigma_rot << "," << r.sigma_trans << "," << r.innovation << "\n";
    }
  });
  if (options.write_keyframe_clouds) {
    // One cloud per keyframe in its LiDAR frame, and T_world_lidar per cloud: a user can rebuild the map at
    // any resolution, or from a subset. Files of other names in the directory are left alone.
    const std::filesystem::path dir = out / "keyframe_clouds";
    std::filesystem::create_directories(dir);
    Trajectory poses;
    const Trajectory keyframes = estimator.keyframePoses();
    for (size_t k = 0; k < keyframes.size(); ++k) {
      char name[32];
      std::snprintf(name, sizeof(name), "%06zu.pcd", k);
      writePcdBinary((dir / name).string(), estimator.keyframeCloud(k));
      poses.push_back({keyframes[k].t, estimator.keyframeLidarPose(k)});
    }
    writeTum((dir / "poses.tum").string(), poses);
  }
  if (!options.write_map) return 0;
  const auto map = options.map_leaf > 0 ? estimator.globalMap(options.map_leaf) : estimator.globalMap();
  writePcdBinary((out / "map.pcd").string(), map);
  return map.size();
}

}  // namespace legslam::io
