# Prompt texts of the two-phase VLM query (TReF-6 paper, Appendix "Prompt to VLM"), adapted:
# the paper's instructions unchanged, plus an explicit answer format so the answer can be parsed,
# and the stricter instruction sent once when an answer cannot be parsed.
# Placeholders: {task_label} (phase 2). Loaded by tref6_ros.perception.grounding.prompts.

phase1:
  system: >-
    You are a motion understanding expert.
  user: |-
    Provided is an image showing the initial state of a robot task, overlaid with the robot's full demonstration trajectory (drawn as a coloured line from its start, marked with a circle, to its end, marked with a square).

    Based on the scene context and the projected trajectory, identify the task that the robot is attempting to perform.

    Respond with a concise task label that captures the primary objective of the robot's action. Focus solely on the relevant interaction. Ignore unrelated background objects.

    Examples of valid task labels include: "place object on shelf", "connect two components", "align tool with fixture", "adjust object position", or "slide object along surface".

    Your output should be a short phrase describing the task.
  stricter: |-
    Your previous answer could not be used. Reply with the task label only: one short phrase of at most 8 words, on a single line, with no explanation, no quotes and no prefix.

phase2:
  system: >-
    You are an environment reasoning expert.
  user: |-
    Provided is an image of the environment annotated with a projected spatial influence point (the magenta circle with a cross), inferred from the robot's demonstration.

    The task is {task_label}. Your goal is to reason about fine-grained, task-relevant environmental features based on the task and influence point. In particular:
    - Detect precise structural features that are critical for completing the task.
    - Avoid vague descriptions like "cabinet" or "box". Instead, refer to specific parts, boundaries, or interaction affordances.

    Based on the influence point and the task:
    1. Describe the fine-grained environmental feature that the projected point corresponds to that is related to the task. Be specific about the geometry, material, or function if relevant.
    2. Specify where the robot should grasp or interact with the object to successfully complete the task, using fine-grained features as references. Be specific about the geometry, material, or function if relevant.

    Do not mention unrelated scene elements.

    Provide two short phrases: one for the influence point description and one for the grasp location.
    Answer in exactly this form:
    (1) <influence point description>
    (2) <grasp location>

    Example (task: open cabinet door):
    (1) thin blue seam between the cabinet door and the frame, along the hinge edge
    (2) little metal door handle
  stricter: |-
    Your previous answer could not be used. Reply with exactly two lines and nothing else:
    (1) <short phrase naming the feature under the influence point, with its colour and shape>
    (2) <short phrase naming where to grasp or interact, with its colour and shape>

# Limits the parser applies to an answer before it asks again.
parsing:
  max_label_words: 12
  max_phrase_words: 40
