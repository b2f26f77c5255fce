"""A minimal robot file for the tests: our humanoid, its legs and a stance."""

HUMANOID_FILE = """
[model]
mjcf = "morphwalk:humanoid"
base = "pelvis"
[feet.left]
body = "left_foot"
[feet.right]
body = "right_foot"
[legs]
left = ["left_hip_yaw", "left_hip_roll", "left_hip_pitch", "left_knee", "left_ankle_pitch", "left_ankle_roll"]
right = ["right_hip_yaw", "right_hip_roll", "right_hip_pitch", "right_knee", "right_ankle_pitch", "right_ankle_roll"]
[stance]
com_height_m = 0.26
"""
