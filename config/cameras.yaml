# Camera mountings (tref6_ros.perception.mounting).
#
# Fixed cameras: the pose is that of the camera's OPTICAL frame (z forward along the viewing
# direction, x right, y down; the frame the images are stamped with) in base_link, as
# xyz (m) + quat_xyzw (ROS order x, y, z, w). A `look_at: {eye, target, up}` entry may be
# given instead of xyz + quat_xyzw and builds the same kind of pose.
# `intrinsics` is a preset name of tref6_ros.perception.camera (REALSENSE_D435,
# KINOVA_WRIST_COLOR, KINOVA_WRIST_DEPTH) or a mapping {fx, fy, cx, cy, width, height, d}.
#
# The wrist camera's mounting on end_effector_link is a fact of Kinova's description and is
# in code (mounting.T_EE_CAMERA_LINK); a hand-eye calibration can override it per call.
fixed:
  default: realsense_front
  cameras:
    realsense_front:
      # Above and to the left of the arm base, 0.8 m from the work area, looking down ~50 deg:
      # look_at eye (0.0, 0.15, 0.72), target (0.52, 0.0, 0.10), up +z.
      intrinsics: REALSENSE_D435
      frame_id: camera_color_optical_frame
      parent_frame: base_link
      xyz: [0.0, 0.15, 0.72]
      quat_xyzw: [-0.562893, 0.748218, -0.280625, 0.211118]
