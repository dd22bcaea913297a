# A run of consecutive trajectory samples on /deformd/trajectory (RELIABLE, VOLATILE). A stream is
# the chunks of one trajectory_id in sequence_number order, 0, 1, 2, ...; the last one has is_final
# set.
# stamp: the planned start of the trajectory; frame_id: the world frame W.
std_msgs/Header header
string object_id
uint64 trajectory_id
uint32 sequence_number
bool is_final
# Sampling rate of the stream, Hz.
float64 rate_hz
TrajectorySample[] samples
