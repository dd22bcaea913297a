# The heartbeat deformd publishes on /deformd/status (RELIABLE, TRANSIENT_LOCAL, depth 1): what map
# it plans in, how big its library and roadmaps are, how full its request queue is, and how fast it
# has been answering.
# stamp: when this heartbeat was sent.
std_msgs/Header header
# deformd's version and its state in words ("serving", "stopping", "planning not available").
string version
string state
# Seconds since deformd started.
float64 uptime_s
# The world snapshot in force: its version (0: no map yet) and age, s.
bool has_map
uint64 map_version
float64 map_age_s
# Why the last OctoMap was rejected; empty when it was accepted.
string last_map_error
ObjectStatus[] objects
# Requests waiting for a worker, and the most that may wait before new ones get BUSY.
uint32 queue_depth
uint32 queue_capacity
uint64 requests_received
uint64 replies_sent
# Reply latency (request received to reply written) over recent requests, ms; 0 when none.
float64 latency_p50_ms
float64 latency_p99_ms
# Plan requests whose bytes did not decode as a Plan_Request (each answered INVALID_REQUEST).
uint64 requests_undecodable
# Plan requests refused unanswered: their rmw_cyclonedds_cpp request header was malformed.
uint64 requests_bad_header
# Remote readers and writers whose QoS is incompatible with one of deformd's endpoints (each
# logged with the policy that failed), since deformd started.
uint64 incompatible_qos
# Plan requests answered BUSY because every limits.max_streams place for a stream was taken.
uint64 streams_refused
# ha.role ("primary" or "standby"; empty: deformd runs alone) and the ownership strength of its
# reply and trajectory writers (0 without ha), so that a second deformd serving the same objects
# can tell whether it may stand by.
string ha_role
uint32 ownership_strength
