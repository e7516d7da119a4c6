#!/usr/bin/env python3
"""Formats the runs under a results directory (scripts/results) as docs/results.md. Standard library only."""
import json
import os
import sys

out = sys.argv[1]


def load(path):
    p = os.path.join(out, path, "summary.json")
    if not os.path.exists(p):
        return None
    with open(p) as f:
        return json.load(f)


def num(s, key):
    if s is None:
        return "missing"
    if s.get("diverged"):
        return "diverged"
    v = s.get("metrics", {}).get(key)
    return "-" if v is None else "%.3f" % v


def row(label, s, extra=""):
    return "| %s | %s | %s | %s | %s | %s | %s |%s" % (
        label, num(s, "dz"), num(s, "dxy"), num(s, "ate_rmse"), num(s, "max_abs_dz"),
        "yes" if (s or {}).get("diverged") else "no",
        "%.1f" % s["metrics"]["path_length_m"] if s and s.get("metrics") else "-", extra)


def revisit_and_loop_rows(world):
    """The compare --revisits and compare --loop-closure rows of a world."""
    rows = []
    for mode in ("off", "serial", "parallel"):
        s = load(os.path.join(world, "compare_revisits", mode))
        rv = (s or {}).get("revisit", {})
        label = "%s + revisits" % ("baseline" if mode == "off" else mode)
        if rv:
            label += " (%s factors)" % rv.get("factors", "-")
        rows.append(row(label, s))
    for mode in ("off", "serial", "parallel"):
        s = load(os.path.join(world, "compare_loop_closure", mode))
        lc = (s or {}).get("loop_closure", {})
        refused = sum(lc.get(k, 0) for k in ("rejected_fitness", "rejected_gate", "rejected_ambiguous",
                                             "rejected_inconsistent"))
        label = "%s + loop closure" % ("baseline" if mode == "off" else mode)
        if lc:
            label += " (%s loops accepted, %s refused)" % (lc.get("accepted", "-"), refused)
        rows.append(row(label, s))
    return rows


head = "| run | dz (m) | dxy (m) | ATE (m) | max abs dz (m) | diverged | path (m) |\n|---|---|---|---|---|---|---|"
lines = ["# legslam results", "",
         "Regenerate with `scripts/results` (simulates the loops, runs every configuration, rewrites this file).",
         "Simulated with `legslam sim --seed 1` and the simulator's default error sources (LiDAR ring elevation",
         "bias, LiDAR-IMU misalignment and clock offset, IMU biases, leg-odometry scale/yaw/contact-chain errors).",
         "dz/dxy: loop-closure discrepancy after the translation+yaw start alignment; max abs dz: largest",
         "elevation error along the whole run; ATE after SE3 Umeyama alignment.", "",
         "Reading the tables: compare each parallel row's max abs dz with the baseline's (the elevation drift",
         "the kinematic lane is there to remove). The body-frame coupling with the paper's loose sigmas only holds",
         "while the kinematic lane stays near the LiDAR lane horizontally: its z residual lives in x_k's body frame,",
         "so a sideways offset times the tilt leaks into it (compare it with the tight-rotation row). dxy is the",
         "LiDAR lane's own horizontal drift, which the kinematic lane does not address by design; its spread",
         "across the sweeps shows how sensitive that drift is to small changes. The fixed-boundary rows hold the",
         "nodes before the fixed-lag window constant instead of marginalizing them (`smoother.marginalize: false`):",
         "the gyro bias then stays near its first few seconds' estimate and the yaw drifts steadily. The loop",
         "closure rows (`--loop-closure`) show what a user with revisits gets; the paper's comparison, and the",
         "rows above them, run without it, because closing the loop hides the drift the kinematic lane removes.",
         "For the same reason every other row runs without revisit registration (`revisit.enabled: false`), which",
         "`legslam run` has on by default: the revisit rows (`compare --revisits`) show what a user gets from it",
         "with loop closure off (the loop's last metres are walked over its start, and the old map pulls the",
         "pose back; docs/config.md).",
         "The FK rows replace the gait controller's odometry by legslam's own from the joint states, foot forces",
         "and the URDF (`kinematic.source: joints`); `symmetric` couples the lanes in all six axes and weights",
         "each leg step by the FK odometry's contact-quality covariance (the simulated controller reports a",
         "constant covariance, so its symmetric row uses the configured step sigmas). Read the FK rows with the",
         "last row of each table: by default the simulated controller knows the true roll and pitch, which no",
         "onboard estimator does. A leg odometry's roll/pitch error turns into climb (0.1 deg is 0.17 m per",
         "100 m), and a controller levelling with the robot's IMU inherits the accelerometer's bias and the IMU's",
         "mounting error as a tilt (`legslam sim --controller-imu-tilt`; here 0.26 deg roll, 0.19 deg pitch).",
         "That row is the realistic controller. The kinematic lane estimates such a tilt against the LiDAR lane's",
         "attitude (a body-fixed odometry tilt apart from the map's world-fixed one, `kinematic.tilt_estimate`)",
         "and takes the climb it causes out of the elevation priors; the rows marked \"paper's lane\" run",
         "without it and without slip detection. The estimate is as good as the LiDAR lane's own body-fixed",
         "attitude error allows (0.05-0.1 deg here), which is why it costs the ideal controller some of its",
         "elevation. The FK odometry levels with the same IMU and gets the same correction. Its gyro bias comes from the standing start",
         "(`robot.start_gyro_bias`); the row without it shows the gyro's share of the tilt (bias /",
         "`robot.tilt_gain`), which on seed 1 happens to cancel part of the accelerometer's (seed 2, in",
         "docs/config.md, does not). Symmetric fusion improves dxy and ATE over parallel with either odometry.",
         ""]
for world in ("factory", "cocopark"):
    lines += ["## %s" % world, "", head]
    for mode, label in (("off", "baseline (off)"), ("serial", "serial"), ("parallel", "parallel (world z, default)")):
        lines.append(row(label, load(os.path.join(world, "compare", mode))))
    lines.append(row("parallel (body z, paper's sigmas)", load(os.path.join(world, "parallel_body"))))
    lines.append(row("parallel (body z, rotation sigma 0.02)", load(os.path.join(world, "parallel_body_tight"))))
    lines += revisit_and_loop_rows(world)
    lines.append(row("parallel, FK odometry from raw joints", load(os.path.join(world, "parallel_joints"))))
    lines.append(row("symmetric, FK odometry from raw joints", load(os.path.join(world, "symmetric_joints"))))
    lines.append(row("parallel, FK odometry without the standing start's gyro bias",
                     load(os.path.join(world, "parallel_joints_no_start_gyro"))))
    lines.append(row("symmetric, controller odometry", load(os.path.join(world, "symmetric_controller"))))
    lines.append(row("baseline, fixed-boundary window", load(os.path.join(world, "off_fixed_boundary"))))
    lines.append(row("parallel, fixed-boundary window", load(os.path.join(world, "parallel_fixed_boundary"))))
    lines.append(row("baseline, seed 2", load(os.path.join(world, "seed2_off"))))
    lines.append(row("parallel, seed 2", load(os.path.join(world, "seed2_parallel"))))
    lines.append(row("parallel, the paper's lane (no tilt estimate, no slip detection)",
                     load(os.path.join(world, "parallel_paper_lane"))))
    lines.append(row("parallel, controller odometry levelled by the IMU (`sim --controller-imu-tilt`)",
                     load(os.path.join(world, "parallel_imu_tilt_controller"))))
    lines.append(row("... the same with the paper's lane (no tilt estimate, no slip detection)",
                     load(os.path.join(world, "parallel_imu_tilt_controller_paper_lane"))))
    lines.append(row("... the same with loop closure", load(os.path.join(world, "parallel_imu_tilt_controller_loop_closure"))))
    lines.append("")
lines += ["## city (repetitive streets)", "",
          "`legslam sim --world city` (~400 m around one block of identical building modules, pillars exactly every",
          "5 m, lamp posts every 15 m, parked cars; docs/config.md, \"Repetitive streets\"): whether revisits and",
          "loop closure find the true alignment where the one a pillar spacing off fits about as many features",
          "(loops.csv in each loop-closure run lists every attempt with its registered pose).", "",
          head]
for mode, label in (("off", "baseline (off)"), ("serial", "serial"), ("parallel", "parallel (world z, default)")):
    lines.append(row(label, load(os.path.join("city", "compare", mode))))
lines += revisit_and_loop_rows("city")
lines.append("")
lines += ["## park (natural terrain)", "",
          "`legslam sim --world park` (rolling grass hills, ~10 m of relief per 350 m, open tree crowns, people",
          "walking about; docs/terrain.md) on three seeds, the 16-ring LiDAR at its default 1800 columns and, on one",
          "loop, a coarser 900; a forced loss (the LiDAR blind for 8 s, `--occlude 40:8:0`); and the independent",
          "park recording of ../shared/data/park_sample (29 m; real LIO-SAM on it: end error 0.019 m, ATE 0.039 m).",
          "The baseline's end error on the 350 m loops comes mostly from the simulated IMU's bias random walks (the",
          "same loop without them: 0.09 % of the path).", "",
          "| run | dz (m) | dxy (m) | ATE (m) | max abs dz (m) | diverged | path (m) | ATE / dxy, % of path | episodes |",
          "|---|---|---|---|---|---|---|---|---|"]


def park_row(label, s):
    if s is None or not s.get("metrics"):
        return row(label, s, " - | - |")
    m = s["metrics"]
    return row(label, s, " %.2f / %.2f | %d |" % (100 * m["ate_rmse"] / m["path_length_m"],
                                                 100 * m["dxy"] / m["path_length_m"],
                                                 s["diagnostics"]["divergence_episodes"]))


for seed in (1, 2, 3):
    for length in (100, 350):
        for columns in (1800, 900):
            name = "park%d_seed%d_%d" % (length, seed, columns)
            if columns == 900 and not (seed == 1 and length == 350):
                continue
            for mode, label in (("off", "baseline"), ("parallel", "parallel")):
                lines.append(park_row("%d m, seed %d, %d columns: %s" % (length, seed, columns, label),
                                      load(os.path.join("park", name, mode))))
for mode, label in (("off", "baseline"), ("parallel", "parallel")):
    lines.append(park_row("100 m, seed 1, 8 s blind: " + label, load(os.path.join("park", "park100_blind", mode))))
for mode, label in (("off", "baseline"), ("parallel", "parallel"),
                    ("off_no_prior", "baseline without the IMU prior (`lidar_odometry.imu_prior: false`)")):
    lines.append(park_row("park_sample recording: " + label, load(os.path.join("park", "park_sample", mode))))
lines.append("")
lines += ["## Sweeps on factory (parallel, world-frame coupling)", "", "Coupling z sigma (other sigmas as default):", "",
          head]
for zs in ("0.005", "0.02 (default)", "0.05", "0.2", "1.0"):
    key = zs.split()[0]
    s = load(os.path.join("factory", "compare", "parallel")) if "default" in zs else load(
        os.path.join("factory", "sweep_coupling_" + key))
    lines.append(row("z sigma " + zs, s))
lines += ["", "Elevation prior sigma:", "", head]
for es in ("0.01", "0.05", "0.3 (default for a controller's odometry)", "1.0", "none"):
    key = es.split()[0]
    s = load(os.path.join("factory", "compare", "parallel")) if "default" in es else load(
        os.path.join("factory", "sweep_prior_" + key))
    lines.append(row("prior sigma " + es, s))
lines.append("")
print("\n".join(lines))
