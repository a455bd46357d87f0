# Stand-in for control_msgs/msg/GripperCommand (Jazzy 5.8.0).
float64 position
float64 max_effort
