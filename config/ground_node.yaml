# Defaults of ground_node (ros2 run tref6_ros ground_node --ros-args --params-file config/ground_node.yaml)
# The grounding core's own settings (refinement, segmenter thresholds, prompts) are in
# config/grounding.yaml and config/prompts.yaml; the fixed cameras in config/cameras.yaml.
ground_node:
  ros__parameters:
    vlm_backend: offline          # offline (a stand-in that names the segment by colour and shape, NOT a VLM) | openai
    vlm_base_url: https://api.openai.com/v1   # openai: e.g. http://localhost:11434/v1 (Ollama), http://localhost:8000/v1 (vLLM)
    vlm_model: gpt-4o             # openai: model name
    vlm_timeout: 60.0             # s, each request (0.1 .. 600)
    vlm_max_retries: 1            # retries of a failed / timed-out request; the malformed-answer retry is separate
    vlm_api_key_env: TREF6_VLM_API_KEY,OPENAI_API_KEY   # variable NAMES, tried in order; never the key itself
    task_label: ""                # offline backend's task label ("" = grounding.yaml vlm.offline.task_label)
    segmenter: offline            # offline | grounded_sam (optional extra: requirements-grounded-sam.txt)
    grounded_sam_dino_path: ""    # grounded_sam: local GroundingDINO checkpoint directory
    grounded_sam_sam_path: ""     # grounded_sam: local SAM checkpoint directory
    camera_mount: fixed           # fixed (config/cameras.yaml) | wrist (FK of the joint state + Kinova mounting)
    camera_name: ""               # fixed: entry of config/cameras.yaml ("" = its default)
    base_frame: base_link         # frame of influence point, demo path and all outputs (no tf lookup)
    auto_ground_scene: true       # ground the first camera frame that arrives after each demo grounding
    continuous: false             # keep grounding newer frames (at most once per scene_period)
    scene_period: 1.0             # s, shortest interval between automatic scene groundings
    scene_wait: 5.0               # s, ~/ground_scene waits this long for a complete RGB-D frame
    sync_tolerance: 0.1           # s, colour / depth / camera_info (/ wrist joint state) stamps agree within this
    settle_time: 0.5              # s, ground the demo once its inputs were unchanged this long
    match_influence_stamp: true   # the influence point must carry the demo path's header stamp (infer_node does)
    publish_vlm_images: false     # also publish the two VLM query images on /tref6/vlm/*
    save_dir: ""                  # PNGs of the VLM images and debug images ("" = none)
    snapshot_prefix: /tref6/demo/snapshot   # record_node's start-state snapshot namespace
