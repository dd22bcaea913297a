# The steel plate on a real scan (data/octomap/geb079.bt, a building floor, 0.08 m voxels): from
# the corridor (y in about [-1.2, 1.1] m) through a doorway in its south wall (wall y in
# [-1.6, -1.28]; opening x in [2.56, 3.20] at z 0.56-1.44 m) into the room behind it, low enough
# (z 0.6-0.8 m) to pass under the room's unobserved streaks above z = 0.96 m.
# The plate is held upright (roll and yaw 90 degrees: its length along y, its width along z, its
# bow along +x), so it threads the doorway edge first. Space the sensor never saw is an obstacle
# (unknown_space: occupied), and the plate keeps one voxel of clearance from everything.
name: geb079-plate
description: the steel plate from the corridor of a scanned floor into a room through a doorway
object: ../objects/paper-steel-plate.yaml
map:
  file: ../../data/octomap/geb079.bt
unknown_space: occupied
workspace:              # the corridor near the doorway and the room behind it (m, W)
  min: [2.3, -2.7, 0.45]
  max: [3.5, -0.3, 0.95]
placements:             # O on the plate's first held edge, the plate 0.5 m on in +y; upright
  origin:               # a box per region, origins drawn in their union
    - {min: [2.40, -1.15, 0.65], max: [3.30, -0.95, 0.75]}  # the corridor before the doorway
    - {min: [2.60, -2.35, 0.65], max: [3.00, -1.15, 0.75]}  # through the doorway into the room
  rpy_min: [1.5707963267948966, 0, 1.5707963267948966]
  rpy_max: [1.5707963267948966, 0, 1.5707963267948966]
start: {m: [0.5], xyz: [2.86, -1.0, 0.7], rpy: [1.5707963267948966, 0, 1.5707963267948966]}
goal: {m: [0.5], xyz: [2.86, -2.33, 0.7], rpy: [1.5707963267948966, 0, 1.5707963267948966]}
planner:
  placements_per_deformation: 20
  neighbors: 20
  enhancement_nodes: 0
  walk_reflections: 3
  walk_steps: 20
  seed: 1
library:                # as plate-u-hole's, so one cached library serves both
  samples: 40
  neighbors: 8
  max_step_displacement: 0.005
budget:
  max_collision_checks: 50000
limits:
  m_velocity: [0.05]
  m_acceleration: [0.1]
  placement_velocity: [0.2, 0.2, 0.2, 0.5, 0.5, 0.5]
  placement_acceleration: [0.4, 0.4, 0.4, 1.0, 1.0, 1.0]
  sample_rate_hz: 50
