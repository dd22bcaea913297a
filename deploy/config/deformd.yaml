# deformd service configuration: `deformd serve --config deploy/config/deformd.yaml`.
# Relative paths are taken from this file's folder. Every field is checked at start; a wrong one
# is refused with its name.
dds:
  domain_id: 20                        # ROS_DOMAIN_ID of the ROS 2 nodes to talk to (0..232)
  profile: ../fastdds/udp_loopback.xml # or ../fastdds/shm.xml; never Fast DDS's builtin defaults

objects:                               # what clients may name in Plan_Request.object_id
  - id: paper-steel-plate
    object_file: ../objects/paper-steel-plate.yaml
    library: ../../var/paper-steel-plate.dlib
    build_missing_library: true        # false: refuse to start when the library file is missing
  - id: cable
    object_file: ../objects/cable.yaml
    library: ../../var/cable.dlib
    build_missing_library: true

workspace:                             # where object placements X_WO may be, world frame W, m
  min: [-1.0, -1.0, 0.0]
  max: [1.0, 1.0, 1.5]

workers: 2                             # planner threads

limits:
  request_queue: 16                    # waiting requests; one more is answered BUSY
  min_stream_rate_hz: 1.0              # accepted Plan_Request.stream_rate_hz
  max_stream_rate_hz: 1000.0
  max_deadline_s: 30.0                 # largest accepted Plan_Request.deadline_s

status_period_s: 1.0                   # heartbeat on rt/deformd/status
log_level: info                        # debug, info, warning or error
