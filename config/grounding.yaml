# Grounding of the influence point in RGB-D images (tref6_ros.perception.grounding).
# Every key can be overridden by a keyword parameter of the matching function / node parameter.

vlm:
  backend: offline            # offline | openai
  openai:                     # any OpenAI-compatible chat-completions endpoint with image input
    base_url: https://api.openai.com/v1   # e.g. http://localhost:11434/v1 (Ollama), :8000/v1 (vLLM)
    model: gpt-4o
    timeout_s: 60.0
    max_retries: 2            # transport retries; the malformed-answer retry is separate (one)
    max_tokens: 300
    temperature: 0.0
    api_key_env: [TREF6_VLM_API_KEY, OPENAI_API_KEY]   # names only; the key is never logged
  offline:                    # stand-in for a VLM: names the segment under the projected point
    task_label: manipulate the feature at the influence point
    search_radius_m: 0.06     # segments farther than this (3D) from the point are not considered
    interaction_index: 0      # trajectory sample taken as where the robot first interacts

depth:                        # tref6_ros.perception.grounding.rgbd.tolerance_scale
  reference_noise_m: 0.0025   # depth noise at 1 m the depth tolerances below are set for (a D4xx)
  adapt_to_noise: true        # a frame measured noisier scales every depth tolerance up

segmentation:
  backend: offline            # offline | grounded_sam
  offline:                    # HSV colour + shape words, cut along depth steps
    min_component_px: 12      # smaller components (pixels or valid 3D points) are noise
    depth_edge_m: 0.015       # depth step at 1 m (scaled by range^2) that separates segments
    open_px: 0                # morphological opening radius (px) of each colour mask
    close_px: 1               # closing radius (px), bridges speckle inside a feature
    plane_split_m: 0.008      # RANSAC inlier distance when splitting a handle off its door
    hint_radius_m: 0.06       # with an influence point: the named colour must come this near it
    shape:                    # tref6_ros.perception.grounding.shapes.ShapeParams
      elongation: 3.0         # length / width above this: rod or strip
      plane_width_m: 0.10     # second extent above this: a plane
      stand_out: 0.3          # ring fraction behind the segment above this: stands out
      jump_m: 0.012           # a ring pixel this far behind the segment counts as behind
      ring_px: [2, 6]         # ring between these dilation radii (px)
  grounded_sam:               # optional extra: pip install torch transformers
    dino_path: ""             # local directory of a GroundingDINO checkpoint (save_pretrained)
    sam_path: ""              # local directory of a SAM checkpoint
    box_threshold: 0.30
    text_threshold: 0.25
    device: cpu

refine:                       # tref6_ros.perception.grounding.refine.RefineParams
  anchor: shape               # shape: anchor set by shape class | nearest: nearest mask point
  normal_support: surface     # surface: RANSAC plane around the feature | mask: feature only
  normal_radius_m: 0.04       # normal from the points within this radius of the refined point
  normal_max_nn: 1000         # ... at most this many of them (open3d hybrid KD-tree search)
  plane_inlier_m: 0.006       # RANSAC inlier distance at 1 m (scaled by range^2)
  min_points: 20              # fewer valid depth points in a mask -> ValueError
  min_normal_points: 10       # fewer points for the normal -> "normal undefined"
  max_flatness: 0.3           # smallest / middle eigenvalue above this: no surface
  min_width_px: 0.75          # image spread across the points' main line below this: collinear
  rod_top_band_m: 0.006       # rod top = median axial position within this of the top
  max_normal_deviation_deg: 25.0  # surface support: own normal this close to the plane's
  exclude_px: 2               # surface support leaves out the feature's mask dilated by this (px)
  edge_jump_m: 0.015          # ... and depth steps above this at 1 m (scaled by the noise)
  max_normal_std_deg: 0.5     # normal's std above this: the support window grows ...
  max_radius_growth: 2.0      # ... by 1.5 up to this many times normal_radius_m
  surface_radius_m: 0.12      # a flush feature's carrier plane (and a rod's surface) fitted this wide
  max_rms_ratio: 0.45         # its inliers' RMS / inlier band above this: no single plane, refused
  max_height_m: 0.1           # the interaction stands at most this high on the feature's surface
  max_rod_tilt_deg: 20.0      # a rod's axis = its surface's normal when its points agree this well
  max_end_on_deg: 45.0        # a rod with no visible axis on a surface seen more obliquely: refused
