"""The physical world: MuJoCo models of the Gen3, its gripper, the cameras and the task objects."""
