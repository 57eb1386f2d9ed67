# All markers tracked in one camera frame.
# header.stamp: acquisition time of the frame; header.frame_id: the camera.

std_msgs/Header header
uint64 frame_index        # frame counter of the source
uint32 dropped_before     # frames missing between the previous frame and this one
Marker[] markers
