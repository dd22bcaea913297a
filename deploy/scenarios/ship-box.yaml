# Paper §5.2, Fig. 8 (a plate put into a box of a ship assembly): a box open from above, the spline
# plate (0.5 m, its held edges 0.465..0.497 m apart) almost as long as the box (0.54 m inside), a
# small part on the box's floor. The box's rim carries a ledge 0.03 m deep at each end, 0.10 m above
# the floor, so the opening is 0.48 m long: shorter than the nearly flat plate of the start and
# goal (held edges 0.495 m apart), longer than the plate bowed to 0.47 m. Why the undeformed plate
# cannot go in: level, it is 0.495 m long against the 0.48 m opening; tilted, it needs
# cos α ≤ 0.48 / 0.495 (α ≥ 14°), i.e. 0.12 m of height below the ledges, where the box has
# 0.10 m; turned about the vertical it only grows longer in x. Bowed upwards it goes down through
# the opening, its ends under the ledges, and straightens there, its middle clear of the part.
# The part (0.08 × 0.1 × 0.03 m) keeps the plate off the middle of the floor: a shape bowed
# downwards cannot go low. tests/service checks that held rigid the planner finds no path.
name: ship-box
description: bow the spline plate into a box of a ship assembly, under its ledges (paper Fig. 8)
object: ../objects/paper-spline-plate.yaml
map:
  resolution: 0.01
# m: the scene is drawn to the voxel (passages a voxel or two wider than the object), so the
# default clearance of one voxel (0.01 m) plus the check step would close them: 2 mm here.
clearance: 0.002
workspace:
  min: [-0.27, -0.14, 0.0]
  max: [0.27, 0.14, 0.35]
placements:             # O is on the fixed held edge; the plate extends along +x
  origin: {min: [-0.25, -0.02, 0.0], max: [-0.22, 0.02, 0.3]}
  rpy_min: [0, 0, 0]
  rpy_max: [0, 0, 0]
start: {m: [0.495, 0.0, 0.0], xyz: [-0.2475, 0.0, 0.25], rpy: [0, 0, 0]}
goal: {m: [0.495, 0.0, 0.0], xyz: [-0.2475, 0.0, 0.04], rpy: [0, 0, 0]}
planner:
  placements_per_deformation: 60
  neighbors: 20
  enhancement_nodes: 0
  walk_reflections: 3
  walk_steps: 20
  seed: 1
library:
  samples: 100
  neighbors: 8
  max_step_displacement: 0.005
budget:
  max_collision_checks: 20000
limits:
  m_velocity: [0.02, 0.02, 0.2]        # m/s, m/s, rad/s
  m_acceleration: [0.05, 0.05, 0.5]
  placement_velocity: [0.1, 0.1, 0.1, 0.5, 0.5, 0.5]
  placement_acceleration: [0.2, 0.2, 0.2, 1.0, 1.0, 1.0]
  sample_rate_hz: 50
obstacles:
  boxes:
    # the box: floor and walls just outside the workspace (1 mm clear, no voxel inside is marked)
    - {name: floor, min: [-0.28, -0.15, -0.01], max: [0.28, 0.15, -0.001]}
    - {name: wall-x-min, min: [-0.28, -0.15, 0.0], max: [-0.271, 0.15, 0.3]}
    - {name: wall-x-max, min: [0.271, -0.15, 0.0], max: [0.28, 0.15, 0.3]}
    - {name: wall-y-min, min: [-0.27, -0.15, 0.0], max: [0.27, -0.141, 0.3]}
    - {name: wall-y-max, min: [-0.27, 0.141, 0.0], max: [0.27, 0.15, 0.3]}
    # the ledges of its rim, 0.10..0.12 m above the floor: the opening is x in [-0.24, 0.24]
    - {name: ledge-x-min, min: [-0.27, -0.14, 0.1005], max: [-0.2405, 0.14, 0.1195]}
    - {name: ledge-x-max, min: [0.2405, -0.14, 0.1005], max: [0.27, 0.14, 0.1195]}
    # the small part on the floor, in the middle
    - {name: part, min: [-0.0395, -0.0495, 0.0], max: [0.0395, 0.0495, 0.0295]}
