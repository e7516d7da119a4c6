topics:
  lidar: "/points_raw"
  imu: "/imu/data"
  leg_odometry: "/leg_odom"
  joint_states: ""
  foot_contacts: ""
  ground_truth: ""
extrinsics:
  lidar: {translation: [0, 0, 0], rpy: [0, -0, 0]}
  imu: {translation: [0, 0, 0], rpy: [0, -0, 0]}
lidar:
  rings: 16
  columns: 1800
  vertical_fov_deg: [-15, 15]
  min_range: 1
  max_range: 100
  scan_rate_hz: 10
imu:
  acc_noise: 0.02
  gyro_noise: 0.002
  acc_bias_walk: 0.0005
  gyro_bias_walk: 2e-05
  integration_sigma: 0.0001
  gravity: 9.81
  use_orientation: false
  init_window: 0.5
  max_gap: 0.1
  bias_prior_acc_sigma: 0.1
  bias_prior_gyro_sigma: 0.01
robot:
  urdf: ""
  foot_links: []
features:
  curvature_half_window: 5
  edge_threshold: 1
  surf_threshold: 0.1
  sectors_per_ring: 6
  edges_per_sector: 20
  occlusion_depth_jump: 0.3
  parallel_beam_ratio: 0.02
  edge_leaf: 0.2
  surf_leaf: 0.4
matcher:
  max_iterations: 30
  knn: 5
  max_neighbor_dist: 1
  plane_max_residual: 0.2
  robust_scale: 0.1
  max_residual: 1
  degeneracy_threshold: 25
  min_edges: 10
  min_planes: 100
keyframes:
  distance: 1
  angle: 0.2
  max_interval: 5
mapping:
  radius: 50
  keyframe_density: 2
  recent_time: 10
  edge_leaf: 0.2
  surf_leaf: 0.4
  map_leaf: 0.2
lidar_odometry:
  sigmas: [0.002, 0.002, 0.002, 0.02, 0.02, 0.02]
  degenerate_inflation: 10
  max_degenerate_directions: 2
  max_speed: 5
  max_correction: 1
smoother:
  window_keyframes: 15
  window_iterations: 8
  final_iterations: 60
  final_batch: true
  full_every_keyframes: 25
  full_iterations: 10
  threads: 1
kinematic:
  mode: parallel
  coupling_frame: body
  coupling_sigmas: [1, 1, 1, 10, 10, 0.02]
  odometry_sigmas: [0.01, 0.01, 0.02, 0.05, 0.05, 0.01]
  elevation_priors: true
  elevation_prior_sigma: 0.05
  time_offset: 0
  max_gap: 0.25
  reset_jump: 1
