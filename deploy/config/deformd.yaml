# deformd service configuration: `deformd serve --config deploy/config/deformd.yaml`.
# Relative paths are taken from this file's folder. Every field is checked at start; a wrong one
# is refused with its name.
dds:
  domain_id: 20                        # ROS_DOMAIN_ID of the ROS 2 nodes to talk to (0..232)
  profile: ../fastdds/udp_loopback.xml # or ../fastdds/shm.xml; never Fast DDS's builtin defaults
  liveliness_lease_s: 1.0              # deformd's writers' lease: how soon a lost deformd is noticed

objects:                               # what clients may name in Plan_Request.object_id
  # An object's planning settings come from the scenario file it names: placement bounds (where
  # X_WO may be), roadmap options and seed, library build options, work budget, and velocity and
  # acceleration limits (a request's scalings multiply them). A plan over DDS in the scenario's map
  # (`deformctl publish-map --scenario FILE`) is then the plan `deformctl plan-offline --scenario
  # FILE` makes, as long as it is the roadmap's first request and its seed is 0 or the scenario's.
  # Without `scenario:`, give `object_file:`; placements may then be anywhere in `workspace` below,
  # upright, with the scenario-file defaults for everything else.
  # A request's seed (non-zero) replaces the roadmap's only while the roadmap is still empty.
  - id: paper-steel-plate
    scenario: ../scenarios/plate-u-hole.yaml  # its object: ../objects/paper-steel-plate.yaml
    library: ../../var/paper-steel-plate.dlib
    build_missing_library: true        # false: refuse to start when the library file is missing
    # The roadmap grown in the current map is saved here at SIGINT/SIGTERM (with that map, in the
    # same file) and loaded at the next start; only what differs from that map is checked again.
    roadmap: ../../var/paper-steel-plate.roadmap
    # A workspace roadmap grown once with no map over the scenario's placement bounds
    # (`deformctl precompute --scenario ../scenarios/plate-u-hole.yaml --out
    # ../../var/plate-u-hole.workspace.roadmap`): loaded at start when no saved roadmap loads, the
    # first map then applied to it as a change from the empty map (whatever may meet an occupied or
    # unknown voxel re-opens, to be checked when a search asks). Refused, with the reason, when it
    # was grown for another library or other bounds, or is damaged; serve then grows as without it.
    # workspace_roadmap: ../../var/plate-u-hole.workspace.roadmap
  - id: paper-spline-plate             # the §5.2 plate (constraint xi1, xi3, theta); ~1 s to build
    scenario: ../scenarios/ship-box.yaml  # its object: ../objects/paper-spline-plate.yaml
    library: ../../var/paper-spline-plate.dlib
    build_missing_library: true
    roadmap: ../../var/paper-spline-plate.roadmap
  # The §5.3 pipe and the cable take minutes to build a library: build it once beforehand
  # (`deformctl precompute --object ../objects/paper-pipe.yaml --out ../../var/paper-pipe.dlib`),
  # then serve it:
  # - id: paper-pipe
  #   scenario: ../scenarios/pipe-base.yaml
  #   library: ../../var/paper-pipe.dlib
  #   build_missing_library: false

workspace:                             # where object placements X_WO may be, world frame W, m
  min: [-1.0, -1.0, 0.0]
  max: [1.0, 1.0, 1.5]

workers: 2                             # planner threads

limits:
  request_queue: 16                    # waiting requests; one more is answered BUSY
  max_streams: 8                       # clients streaming (or planning) at once; one more: BUSY
  min_stream_rate_hz: 1.0              # accepted Plan_Request.stream_rate_hz
  max_stream_rate_hz: 1000.0
  max_deadline_s: 30.0                 # largest accepted Plan_Request.deadline_s

map_limits:                            # what one OctoMap may cost, after it is clipped to the
                                       # workspace and the objects' placement workspaces (grown
                                       # by workspace_margin_m); over a limit it is refused by
                                       # name and the map in force stays. Sized for 512 MB.
  max_message_mb: 64                   # encoded size of a map message
  max_memory_mb: 160                   # decode + clipped map + snapshot, estimated beforehand
  max_nodes: 4000000                   # nodes of the clipped map
  max_occupied_leaves: 2000000         # occupied leaves of the clipped, pruned map
  max_occupied_volume_m3: 1000.0       # occupied volume of the clipped map
  workspace_margin_m: 0.25             # growth of the clip box (clearance, check steps)

status_period_s: 1.0                   # heartbeat on rt/deformd/status
log_level: info                        # debug, info, warning or error

# A primary and a standby serving the same objects (README: "A second deformd"): with a role the
# reply and trajectory writers use EXCLUSIVE ownership, and clients must ask for it
# (deformctl --exclusive-ownership); ROS 2 nodes, which read SHARED, then do not match. Without
# this section deformd refuses to start beside another deformd serving one of its objects.
# ha:
#   role: primary                      # primary or standby
#   ownership_strength: 100            # default 100 for a primary, 10 for a standby
#   peer_wait_s: 4.0                   # listen for another deformd; default status_period_s + 3
