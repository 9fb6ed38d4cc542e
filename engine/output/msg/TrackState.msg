# headtrack_msgs/msg/TrackState: one frame of a headtrack rig (topic <pose topic>/state), the fields of
# headtrack's UDP packet beside the geometry_msgs/PoseStamped of the pose topic. Built into a ROS 2
# package named headtrack_msgs, `ros2 topic echo /headtrack/pose/state` reads it; its DDS type is
# headtrack_msgs::msg::dds_::TrackState_ (headtrack_dds.idl).
std_msgs/Header header      # stamp: the camera's timestamp of the frame; frame_id: the rig's name
int64 frame_id              # the frame's number in its source
uint8 mode                  # 0 none, 1 recognize, 2 track
uint8 side                  # the camera the head was tracked in: 0 none, 1 left, 2 right
bool valid                  # a 3D position came out of this frame
float32 confidence          # percent, 0 is a perfect match (SAD / (pixels * 255) * 100)
string user                 # the trained user
geometry_msgs/Point position      # m, median of the last four positions (the pose topic's position)
geometry_msgs/Point raw_position  # m, this frame's triangulated position
float32 edge_distance       # the face window's distance from its image's nearest edge, in face widths; < 0 not located
