# One sample of a planned trajectory: time, actuator constraint m, the object placement X_WO, the
# world poses of both grasp frames, and optionally the shape's sample points.
# Time since the planned start (the chunk header's stamp), s.
float64 time_from_start_s
# Actuator constraint m (the model's units: m, rad).
float64[] constraint
# X_WO: the object frame O in the world W.
geometry_msgs/Pose object_pose
# X_WA1 = X_WO * X_OA1 and X_WA2 = X_WO * X_OA2(m): the two grasp frames in W.
geometry_msgs/Pose grasp1_pose
geometry_msgs/Pose grasp2_pose
# Optional: the deformed shape's surface samples, in W. Empty unless asked for.
geometry_msgs/Point[] shape_points
# The equilibrium branch the deformation is on, as the deformation library numbers its
# branches: for a plate 0 bowed towards +z of O, 1 bowed towards -z (two stable shapes at one
# m); always 0 for an object with one branch. Solve the shape at m from this branch to draw or
# execute the right one.
uint8 branch
