# Stand-in for control_msgs/msg/JointTolerance (Jazzy 5.8.0).
string name
float64 position
float64 velocity
float64 acceleration
