"""Vision: homography estimation, rectification of the camera view, assessment vs the original.

Knows nothing of the env, torch or Stable-Baselines3 (DESIGN.md dependency rule).
"""
