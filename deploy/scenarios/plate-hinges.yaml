# Paper Fig. 1: the plate's held edges placed into two hinges on the side walls of a box open from
# above. The box is 0.44 m long inside, shorter than the 0.5 m plate; each side wall (0.06 m thick,
# 0.3 m high) has a hinge slot 0.05 m deep and 0.1 m high at z = 0.06..0.16 m. The flat plate cannot
# go down into the box (it is longer than the opening) and, pivoting on one hinge, its far end would
# have to pass through the other wall to reach its hinge; bent to d < 0.44 m it goes down, slides
# its first edge into one hinge and straightens, pushing the other edge into the other hinge.
name: plate-hinges
description: lower the bent plate into an open box and straighten it into two hinges (paper Fig. 1)
object: ../objects/paper-steel-plate.yaml
map:
  resolution: 0.01
# m: the scene is drawn to the voxel (passages a voxel or two wider than the object), so the
# default clearance of one voxel (0.01 m) plus the check step would close them: 2 mm here.
clearance: 0.002
workspace:
  min: [-0.36, -0.2, 0.0]
  max: [0.36, 0.2, 0.5]
placements:
  origin: {min: [-0.3, -0.02, 0.05], max: [-0.15, 0.02, 0.4]}
  rpy_min: [0, 0, 0]
  rpy_max: [0, 0, 0]
start: {m: [0.5], xyz: [-0.25, 0.0, 0.34], rpy: [0, 0, 0]}
goal: {m: [0.5], xyz: [-0.25, 0.0, 0.11], rpy: [0, 0, 0]}
planner:
  placements_per_deformation: 60
  neighbors: 20
  enhancement_nodes: 0
  walk_reflections: 3
  walk_steps: 20
  seed: 1
library:
  samples: 40
  neighbors: 8
  max_step_displacement: 0.005
budget:
  max_collision_checks: 60000
obstacles:
  boxes:
    - {name: floor, min: [-0.37, -0.21, -0.01], max: [0.37, 0.21, -0.001]}
    # left wall around its hinge slot (x -0.27..-0.22, y -0.12..0.12, z 0.06..0.16 left free)
    - {name: left-below, min: [-0.28, -0.2, 0.0], max: [-0.22, 0.2, 0.06]}
    - {name: left-above, min: [-0.28, -0.2, 0.16], max: [-0.22, 0.2, 0.3]}
    - {name: left-back, min: [-0.28, -0.2, 0.06], max: [-0.27, 0.2, 0.16]}
    - {name: left-side-a, min: [-0.27, -0.2, 0.06], max: [-0.22, -0.12, 0.16]}
    - {name: left-side-b, min: [-0.27, 0.12, 0.06], max: [-0.22, 0.2, 0.16]}
    # right wall, the mirror image
    - {name: right-below, min: [0.22, -0.2, 0.0], max: [0.28, 0.2, 0.06]}
    - {name: right-above, min: [0.22, -0.2, 0.16], max: [0.28, 0.2, 0.3]}
    - {name: right-back, min: [0.27, -0.2, 0.06], max: [0.28, 0.2, 0.16]}
    - {name: right-side-a, min: [0.22, -0.2, 0.06], max: [0.27, -0.12, 0.16]}
    - {name: right-side-b, min: [0.22, 0.12, 0.06], max: [0.27, 0.2, 0.16]}
