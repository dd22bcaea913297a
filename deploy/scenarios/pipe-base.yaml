# Paper §5.3, Fig. 11: the elastic pipe with one end rigidly attached to a base, the other end moved
# by the actuator around obstacles. Since the fixed end fixes the placement, every deformation is
# one configuration (§5.3: "it does not make sense to generate a deformation and then create many
# placements"): the placement box is the base's single pose, one placement per deformation, and
# the roadmap is the library's graph at that pose, connected by its deformation paths (no
# enhancement, as in the paper). The free end starts 0.1 m to one side (ξ2 = -0.1) and must reach
# the other side (ξ2 = +0.1); a post stands between them under the pipe's free end, its top 0.04 m
# above the pipe's axis, so the straight sideways move of the end (ξ3 = 0) collides and the end
# has to be lifted over the post. Held rigid (its start deformation) the pipe cannot move at all.
name: pipe-base
description: move the free end of a pipe fixed to a base over a post (paper Fig. 11)
object: ../objects/paper-pipe.yaml
map:
  resolution: 0.01
# m: the scene is drawn to the voxel (passages a voxel or two wider than the object), so the
# default clearance of one voxel (0.01 m) plus the check step would close them: 2 mm here.
clearance: 0.002
workspace:
  min: [-0.01, -0.3, 0.0]
  max: [1.05, 0.3, 0.6]
placements:             # the base: O is the centre of the fixed end face, the pipe along +x
  origin: {min: [0.0, 0.0, 0.3], max: [0.0, 0.0, 0.3]}
  rpy_min: [0, 0, 0]
  rpy_max: [0, 0, 0]
start: {m: [0.95, -0.1, 0.0, 0.0, 0.0], xyz: [0.0, 0.0, 0.3], rpy: [0, 0, 0]}
goal: {m: [0.95, 0.1, 0.0, 0.0, 0.0], xyz: [0.0, 0.0, 0.3], rpy: [0, 0, 0]}
planner:
  placements_per_deformation: 1    # N: the one placement of the base
  neighbors: 20                    # K
  enhancement_nodes: 0             # M: none needed (§5.3)
  walk_reflections: 3
  walk_steps: 20
  query_connections: 3             # each join re-walks a long deformation path: 6 cost 5x the plan
  seed: 1
# The paper built 200 nodes in 14.2 min. 30 library deformations (100 edges, about 9 CPU s to
# build; 60 and K = 8 took about 30) solve this query, every path passing the validator, for a
# cold run of 13.5 CPU s. With 20 the nearest deformation to the goal is so far that the
# planner's warm goal solve from it lands beyond the elastic limit.
library:
  samples: 30
  neighbors: 6
  max_step_displacement: 0.005
budget:
  max_collision_checks: 20000
limits:
  m_velocity: [0.05, 0.05, 0.05, 0.2, 0.2]       # m/s (ξ1, ξ2, ξ3), rad/s (θ, φ)
  m_acceleration: [0.1, 0.1, 0.1, 0.5, 0.5]
  placement_velocity: [0.1, 0.1, 0.1, 0.5, 0.5, 0.5]
  placement_acceleration: [0.2, 0.2, 0.2, 1.0, 1.0, 1.0]
  sample_rate_hz: 50
obstacles:
  boxes:
    # the base the fixed end is attached to (just behind the end face, outside the workspace)
    - {name: base, min: [-0.2, -0.1, 0.0], max: [-0.011, 0.1, 0.4]}
    - {name: floor, min: [-0.2, -0.31, -0.01], max: [1.06, 0.31, -0.001]}
    # the post between the end's start and goal, its top 0.04 m above the pipe's axis (z = 0.3)
    - {name: post, min: [0.8605, -0.0195, 0.0], max: [0.9995, 0.0195, 0.3395]}
