# Per-frame leaf kinematics from the tracker, the measured counterpart of HybridState.
# header.stamp: acquisition time of the frame.

std_msgs/Header header
uint64 frame_index
LeafPose natural
LeafPose artificial
float64 separation_m        # distance between the two laminae (artificial tip to natural lamina) [m]
bool separation_valid
