# Paper §5.1, Fig. 6: the steel plate has to bend to pass a U-shaped hole in a wall; walls all
# round. Two low, shallow rooms (0.36 m deep, 0.2 m high, 0.7 m wide) are joined only by a band
# 0.03 m either side of the profile of the plate bent to d = 0.38 m (an arch 0.38 m long and
# 0.143 m high, its held edges 0.03 m above the floor). Why the flat plate (d = 0.5 m, 0.5 x 0.2 m)
# cannot pass: the band's outer box is 0.44 x 0.2 m, whose diagonal (0.48 m) is shorter than the
# plate, so it cannot go width first; and going length first would need its 0.5 m length turned
# through the wall, which a room 0.36 m deep and 0.2 m high does not allow (0.5 cos α ≤ 0.36 needs
# α ≥ 44°, i.e. 0.35 m of height). tests/integration checks it: held rigid, the planner finds no path.
# The wall's boxes come from deploy/scenarios/tools/u_hole_wall.py.
name: plate-u-hole
description: bend the steel plate through a U-shaped hole between two low rooms (paper Fig. 6)
object: ../objects/paper-steel-plate.yaml
map:
  resolution: 0.01      # m, leaf size of the OctoMap the obstacles are rasterised into
# m: the scene is drawn to the voxel (passages a voxel or two wider than the object), so the
# default clearance of one voxel (0.01 m) plus the check step would close them: 2 mm here.
clearance: 0.002
workspace:              # every point of the plate stays inside (m, W)
  min: [-0.35, -0.37, 0.0]
  max: [0.35, 0.37, 0.2]
placements:             # node generation: O's origin uniform in this box, roll-pitch-yaw fixed at 0
  origin: {min: [-0.3, -0.25, 0.0], max: [-0.1, 0.25, 0.12]}
  rpy_min: [0, 0, 0]
  rpy_max: [0, 0, 0]
start: {m: [0.5], xyz: [-0.25, -0.2, 0.1], rpy: [0, 0, 0]}
goal: {m: [0.5], xyz: [-0.25, 0.2, 0.1], rpy: [0, 0, 0]}
planner:
  placements_per_deformation: 60   # N
  neighbors: 20                    # K
  enhancement_nodes: 0             # M
  walk_reflections: 3
  walk_steps: 20
  seed: 1
library:
  samples: 40
  neighbors: 8
  max_step_displacement: 0.005
budget:
  max_collision_checks: 100000
limits:
  m_velocity: [0.05]            # m/s
  m_acceleration: [0.1]         # m/s²
  placement_velocity: [0.1, 0.1, 0.1, 0.5, 0.5, 0.5]
  placement_acceleration: [0.2, 0.2, 0.2, 1.0, 1.0, 1.0]
  sample_rate_hz: 50
obstacles:
  boxes:
    # walls all round, just outside the workspace (1 mm clear of it, so no voxel inside is marked)
    - {name: floor, min: [-0.36, -0.38, -0.01], max: [0.36, 0.38, -0.001]}
    - {name: ceiling, min: [-0.36, -0.38, 0.201], max: [0.36, 0.38, 0.21]}
    - {name: wall-x-min, min: [-0.36, -0.38, 0.0], max: [-0.351, 0.38, 0.2]}
    - {name: wall-x-max, min: [0.351, -0.38, 0.0], max: [0.36, 0.38, 0.2]}
    - {name: wall-y-min, min: [-0.35, -0.38, 0.0], max: [0.35, -0.371, 0.2]}
    - {name: wall-y-max, min: [-0.35, 0.371, 0.0], max: [0.35, 0.38, 0.2]}
    # the wall between the rooms, its U-shaped opening left free
    - {name: wall, min: [-0.350, -0.01, 0.000], max: [-0.340, 0.01, 0.200]}
    - {name: wall, min: [-0.340, -0.01, 0.000], max: [-0.330, 0.01, 0.200]}
    - {name: wall, min: [-0.330, -0.01, 0.000], max: [-0.320, 0.01, 0.200]}
    - {name: wall, min: [-0.320, -0.01, 0.000], max: [-0.310, 0.01, 0.200]}
    - {name: wall, min: [-0.310, -0.01, 0.000], max: [-0.300, 0.01, 0.200]}
    - {name: wall, min: [-0.300, -0.01, 0.000], max: [-0.290, 0.01, 0.200]}
    - {name: wall, min: [-0.290, -0.01, 0.000], max: [-0.280, 0.01, 0.200]}
    - {name: wall, min: [-0.280, -0.01, 0.000], max: [-0.270, 0.01, 0.200]}
    - {name: wall, min: [-0.270, -0.01, 0.000], max: [-0.260, 0.01, 0.200]}
    - {name: wall, min: [-0.260, -0.01, 0.000], max: [-0.250, 0.01, 0.200]}
    - {name: wall, min: [-0.250, -0.01, 0.000], max: [-0.240, 0.01, 0.200]}
    - {name: wall, min: [-0.240, -0.01, 0.000], max: [-0.230, 0.01, 0.200]}
    - {name: wall, min: [-0.230, -0.01, 0.000], max: [-0.220, 0.01, 0.030]}
    - {name: wall, min: [-0.230, -0.01, 0.030], max: [-0.220, 0.01, 0.200]}
    - {name: wall, min: [-0.220, -0.01, 0.000], max: [-0.210, 0.01, 0.008]}
    - {name: wall, min: [-0.220, -0.01, 0.054], max: [-0.210, 0.01, 0.200]}
    - {name: wall, min: [-0.210, -0.01, 0.000], max: [-0.200, 0.01, 0.002]}
    - {name: wall, min: [-0.210, -0.01, 0.070], max: [-0.200, 0.01, 0.200]}
    - {name: wall, min: [-0.200, -0.01, 0.085], max: [-0.190, 0.01, 0.200]}
    - {name: wall, min: [-0.190, -0.01, 0.100], max: [-0.180, 0.01, 0.200]}
    - {name: wall, min: [-0.180, -0.01, 0.000], max: [-0.170, 0.01, 0.002]}
    - {name: wall, min: [-0.180, -0.01, 0.113], max: [-0.170, 0.01, 0.200]}
    - {name: wall, min: [-0.170, -0.01, 0.000], max: [-0.160, 0.01, 0.008]}
    - {name: wall, min: [-0.170, -0.01, 0.125], max: [-0.160, 0.01, 0.200]}
    - {name: wall, min: [-0.160, -0.01, 0.000], max: [-0.150, 0.01, 0.022]}
    - {name: wall, min: [-0.160, -0.01, 0.135], max: [-0.150, 0.01, 0.200]}
    - {name: wall, min: [-0.150, -0.01, 0.000], max: [-0.140, 0.01, 0.038]}
    - {name: wall, min: [-0.150, -0.01, 0.145], max: [-0.140, 0.01, 0.200]}
    - {name: wall, min: [-0.140, -0.01, 0.000], max: [-0.130, 0.01, 0.053]}
    - {name: wall, min: [-0.140, -0.01, 0.154], max: [-0.130, 0.01, 0.200]}
    - {name: wall, min: [-0.130, -0.01, 0.000], max: [-0.120, 0.01, 0.067]}
    - {name: wall, min: [-0.130, -0.01, 0.162], max: [-0.120, 0.01, 0.200]}
    - {name: wall, min: [-0.120, -0.01, 0.000], max: [-0.110, 0.01, 0.080]}
    - {name: wall, min: [-0.120, -0.01, 0.169], max: [-0.110, 0.01, 0.200]}
    - {name: wall, min: [-0.110, -0.01, 0.000], max: [-0.100, 0.01, 0.091]}
    - {name: wall, min: [-0.110, -0.01, 0.175], max: [-0.100, 0.01, 0.200]}
    - {name: wall, min: [-0.100, -0.01, 0.000], max: [-0.090, 0.01, 0.101]}
    - {name: wall, min: [-0.100, -0.01, 0.180], max: [-0.090, 0.01, 0.200]}
    - {name: wall, min: [-0.090, -0.01, 0.000], max: [-0.080, 0.01, 0.110]}
    - {name: wall, min: [-0.090, -0.01, 0.185], max: [-0.080, 0.01, 0.200]}
    - {name: wall, min: [-0.080, -0.01, 0.000], max: [-0.070, 0.01, 0.117]}
    - {name: wall, min: [-0.080, -0.01, 0.189], max: [-0.070, 0.01, 0.200]}
    - {name: wall, min: [-0.070, -0.01, 0.000], max: [-0.060, 0.01, 0.124]}
    - {name: wall, min: [-0.070, -0.01, 0.193], max: [-0.060, 0.01, 0.200]}
    - {name: wall, min: [-0.060, -0.01, 0.000], max: [-0.050, 0.01, 0.129]}
    - {name: wall, min: [-0.060, -0.01, 0.196], max: [-0.050, 0.01, 0.200]}
    - {name: wall, min: [-0.050, -0.01, 0.000], max: [-0.040, 0.01, 0.134]}
    - {name: wall, min: [-0.050, -0.01, 0.198], max: [-0.040, 0.01, 0.200]}
    - {name: wall, min: [-0.040, -0.01, 0.000], max: [-0.030, 0.01, 0.137]}
    - {name: wall, min: [-0.030, -0.01, 0.000], max: [-0.020, 0.01, 0.140]}
    - {name: wall, min: [-0.020, -0.01, 0.000], max: [-0.010, 0.01, 0.142]}
    - {name: wall, min: [-0.010, -0.01, 0.000], max: [0.000, 0.01, 0.143]}
    - {name: wall, min: [0.000, -0.01, 0.000], max: [0.010, 0.01, 0.143]}
    - {name: wall, min: [0.010, -0.01, 0.000], max: [0.020, 0.01, 0.142]}
    - {name: wall, min: [0.020, -0.01, 0.000], max: [0.030, 0.01, 0.140]}
    - {name: wall, min: [0.030, -0.01, 0.000], max: [0.040, 0.01, 0.137]}
    - {name: wall, min: [0.040, -0.01, 0.000], max: [0.050, 0.01, 0.134]}
    - {name: wall, min: [0.040, -0.01, 0.198], max: [0.050, 0.01, 0.200]}
    - {name: wall, min: [0.050, -0.01, 0.000], max: [0.060, 0.01, 0.129]}
    - {name: wall, min: [0.050, -0.01, 0.196], max: [0.060, 0.01, 0.200]}
    - {name: wall, min: [0.060, -0.01, 0.000], max: [0.070, 0.01, 0.124]}
    - {name: wall, min: [0.060, -0.01, 0.193], max: [0.070, 0.01, 0.200]}
    - {name: wall, min: [0.070, -0.01, 0.000], max: [0.080, 0.01, 0.117]}
    - {name: wall, min: [0.070, -0.01, 0.189], max: [0.080, 0.01, 0.200]}
    - {name: wall, min: [0.080, -0.01, 0.000], max: [0.090, 0.01, 0.110]}
    - {name: wall, min: [0.080, -0.01, 0.185], max: [0.090, 0.01, 0.200]}
    - {name: wall, min: [0.090, -0.01, 0.000], max: [0.100, 0.01, 0.101]}
    - {name: wall, min: [0.090, -0.01, 0.180], max: [0.100, 0.01, 0.200]}
    - {name: wall, min: [0.100, -0.01, 0.000], max: [0.110, 0.01, 0.091]}
    - {name: wall, min: [0.100, -0.01, 0.175], max: [0.110, 0.01, 0.200]}
    - {name: wall, min: [0.110, -0.01, 0.000], max: [0.120, 0.01, 0.080]}
    - {name: wall, min: [0.110, -0.01, 0.169], max: [0.120, 0.01, 0.200]}
    - {name: wall, min: [0.120, -0.01, 0.000], max: [0.130, 0.01, 0.067]}
    - {name: wall, min: [0.120, -0.01, 0.162], max: [0.130, 0.01, 0.200]}
    - {name: wall, min: [0.130, -0.01, 0.000], max: [0.140, 0.01, 0.053]}
    - {name: wall, min: [0.130, -0.01, 0.154], max: [0.140, 0.01, 0.200]}
    - {name: wall, min: [0.140, -0.01, 0.000], max: [0.150, 0.01, 0.038]}
    - {name: wall, min: [0.140, -0.01, 0.145], max: [0.150, 0.01, 0.200]}
    - {name: wall, min: [0.150, -0.01, 0.000], max: [0.160, 0.01, 0.022]}
    - {name: wall, min: [0.150, -0.01, 0.135], max: [0.160, 0.01, 0.200]}
    - {name: wall, min: [0.160, -0.01, 0.000], max: [0.170, 0.01, 0.008]}
    - {name: wall, min: [0.160, -0.01, 0.125], max: [0.170, 0.01, 0.200]}
    - {name: wall, min: [0.170, -0.01, 0.000], max: [0.180, 0.01, 0.002]}
    - {name: wall, min: [0.170, -0.01, 0.113], max: [0.180, 0.01, 0.200]}
    - {name: wall, min: [0.180, -0.01, 0.100], max: [0.190, 0.01, 0.200]}
    - {name: wall, min: [0.190, -0.01, 0.085], max: [0.200, 0.01, 0.200]}
    - {name: wall, min: [0.200, -0.01, 0.000], max: [0.210, 0.01, 0.002]}
    - {name: wall, min: [0.200, -0.01, 0.070], max: [0.210, 0.01, 0.200]}
    - {name: wall, min: [0.210, -0.01, 0.000], max: [0.220, 0.01, 0.008]}
    - {name: wall, min: [0.210, -0.01, 0.054], max: [0.220, 0.01, 0.200]}
    - {name: wall, min: [0.220, -0.01, 0.000], max: [0.230, 0.01, 0.200]}
    - {name: wall, min: [0.230, -0.01, 0.000], max: [0.240, 0.01, 0.200]}
    - {name: wall, min: [0.240, -0.01, 0.000], max: [0.250, 0.01, 0.200]}
    - {name: wall, min: [0.250, -0.01, 0.000], max: [0.260, 0.01, 0.200]}
    - {name: wall, min: [0.260, -0.01, 0.000], max: [0.270, 0.01, 0.200]}
    - {name: wall, min: [0.270, -0.01, 0.000], max: [0.280, 0.01, 0.200]}
    - {name: wall, min: [0.280, -0.01, 0.000], max: [0.290, 0.01, 0.200]}
    - {name: wall, min: [0.290, -0.01, 0.000], max: [0.300, 0.01, 0.200]}
    - {name: wall, min: [0.300, -0.01, 0.000], max: [0.310, 0.01, 0.200]}
    - {name: wall, min: [0.310, -0.01, 0.000], max: [0.320, 0.01, 0.200]}
    - {name: wall, min: [0.320, -0.01, 0.000], max: [0.330, 0.01, 0.200]}
    - {name: wall, min: [0.330, -0.01, 0.000], max: [0.340, 0.01, 0.200]}
    - {name: wall, min: [0.340, -0.01, 0.000], max: [0.350, 0.01, 0.200]}
