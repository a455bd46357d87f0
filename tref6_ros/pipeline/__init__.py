"""The TReF-6 chain without ROS: planning a validated motion, and judging it against a scene.

- :mod:`.motion`: skill + task frame + joint state -> validated joint plan (:func:`plan_motion`).
- :mod:`.success`: the three tasks' success criteria against a scene's ground truth.
"""
