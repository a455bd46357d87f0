# ground_node's parameters (grounding of the influence point and the task frames).
# The one source of each parameter's name, type, default, range, description and
# read-only flag, in generate_parameter_library's format (validators: tref6_ros.parameters).
# `ground_node --print-params` prints a params file of the defaults.
ground_node:
  vlm_backend:
    type: string
    default_value: offline
    description: >-
      offline: a stand-in that names the segment under the point by colour and shape (not a
      VLM); openai: an OpenAI-compatible chat-completions endpoint with image input
    validation:
      one_of<>: [[offline, openai]]
  vlm_base_url:
    type: string
    default_value: https://api.openai.com/v1
    description: >-
      openai backend: endpoint base URL (e.g. http://localhost:11434/v1 for Ollama, :8000/v1 for
      vLLM)
  vlm_model:
    type: string
    default_value: gpt-4o
    description: 'openai backend: model name'
  vlm_timeout:
    type: double
    default_value: 60.0
    description: 'openai backend: timeout of each request (s)'
    validation:
      bounds<>: [0.1, 600.0]
  vlm_max_retries:
    type: int
    default_value: 1
    description: >-
      openai backend: retries of a failed or timed-out request (the one retry of a malformed
      answer is separate)
    validation:
      bounds<>: [0, 5]
  vlm_api_key_env:
    type: string
    default_value: TREF6_VLM_API_KEY,OPENAI_API_KEY
    description: >-
      openai backend: NAME(s) of the environment variable(s) holding the API key,
      comma-separated, tried in order; the key itself is never logged or stored
  task_label:
    type: string
    default_value: ''
    description: >-
      offline backend: the task label it answers ('' = config/grounding.yaml's
      vlm.offline.task_label)
  segmenter:
    type: string
    default_value: offline
    description: >-
      offline: HSV colour + shape words + depth connectivity; grounded_sam: GroundingDINO + SAM
      (optional extra, local weights)
    validation:
      one_of<>: [[offline, grounded_sam]]
  grounded_sam_dino_path:
    type: string
    default_value: ''
    description: 'grounded_sam: local directory of the GroundingDINO checkpoint'
  grounded_sam_sam_path:
    type: string
    default_value: ''
    description: 'grounded_sam: local directory of the SAM checkpoint'
  camera_mount:
    type: string
    default_value: fixed
    description: >-
      fixed: static pose of config/cameras.yaml; wrist: Kinova wrist camera posed by the forward
      kinematics of the arm's joint state
    read_only: true
    validation:
      one_of<>: [[fixed, wrist]]
  camera_name:
    type: string
    default_value: ''
    description: 'fixed mount: camera entry of config/cameras.yaml ('''' = its default)'
  base_frame:
    type: string
    default_value: base_link
    description: >-
      frame of the arm's base: the influence point, the demo path and every output are in it (no
      tf lookup)
    read_only: true
  auto_ground_scene:
    type: bool
    default_value: true
    description: >-
      ground the first new camera frame that arrives after each demonstration grounding without
      waiting for ~/ground_scene
  continuous:
    type: bool
    default_value: false
    description: >-
      with auto_ground_scene: keep grounding newer frames, at most once per scene_period (false:
      once per demonstration grounding)
  scene_period:
    type: double
    default_value: 1.0
    description: shortest interval between automatic scene groundings (s)
    validation:
      bounds<>: [0.0, 3600.0]
  scene_wait:
    type: double
    default_value: 5.0
    description: ~/ground_scene waits this long for a complete RGB-D frame (s)
    validation:
      bounds<>: [0.0, 120.0]
  sync_tolerance:
    type: double
    default_value: 0.1
    description: >-
      colour, depth, camera_info (and, for the wrist camera, the joint state) belong together
      when their stamps differ by at most this (s)
    validation:
      bounds<>: [0.0, 10.0]
  settle_time:
    type: double
    default_value: 0.5
    description: >-
      ground the demonstration once its inputs were unchanged this long (s), so that a path and
      its snapshot are grounded together
    validation:
      bounds<>: [0.0, 10.0]
  match_influence_stamp:
    type: bool
    default_value: true
    description: >-
      use the influence point only when its stamp equals the demo path's header stamp (as
      infer_node stamps it); a path with a zero stamp is not checked
  publish_vlm_images:
    type: bool
    default_value: false
    description: >-
      also publish the two images sent to the VLM on /tref6/vlm/trajectory_image and
      /tref6/vlm/point_image (latched)
  save_dir:
    type: string
    default_value: ''
    description: directory for PNGs of the VLM images and the debug images ('' = none)
  snapshot_prefix:
    type: string
    default_value: /tref6/demo/snapshot
    description: namespace of record_node's start-state snapshot
    read_only: true
    validation:
      absolute_topic: []
  scene_points_voxel:
    type: double
    default_value: 0.01
    description: >-
      voxel edge (m) of the new scene's points published on /tref6/scene_points for
      dmp_node's collision check (one point per occupied voxel)
    validation:
      bounds<>: [0.002, 0.1]
