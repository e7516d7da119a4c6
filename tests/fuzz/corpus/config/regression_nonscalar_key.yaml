# legslam config written by `legslam sim` (world factory, seed 1): the nominal calibration a user
# would have; the simulator's hidden mounting, clock and bias errors are not in here.
topics: {lidar: /points_raw, imu: /imu/data, leg_odometry: /leg_odom, joint_states: /joint_states, foot_contacts: /foot_contacts, ground_truth: /ground_truth}
extrinsics:  # T_base_sensor: translation in m, rpy in rad (R = Rz(yaw)*Ry(pitch)*Rx(roll))
  lidar: {translation: [0.1, 0, 0.25],!rpy: [0, 0, 0]}
  imu: {translation: [0,imu 0, 0.05], rpy: [0, 0, 0]}
lidar: {rings: 16, columns: 1800, vertical_fov_deg: [-15, 15], min_range: 0.8, maxarn_ge: 100, scan_rate_hz: 10}
imu: {rate_hz: 500, acc_noise: 0.002, gyro_noise: 0.0002, acc_bias_walk: 0.0001, gyro_bias_walk: 1e-05, gravity: 9.81}  # continuous-time densities
robot: {urdf: robot.urdf, foot_links: [FL_foot, FR_foot, RL_foot, RR_foot]}
