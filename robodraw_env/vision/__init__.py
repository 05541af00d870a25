"""Vision: homography estimation, rectification of the camera view, assessment vs the original.

Knows nothing of the env, torch or Stable-Baselines3 (DESIGN.md dependency rule).

- ``rectify.rectify`` / ``warp_to_reference``: camera image → reference frame
  (markers or rough corners, then ECC or the thesis's GA); ``RectifyConfig``.
- ``binarize.ink_mask``: ink under uneven lighting.
- ``assess.assess``: O_r, R_o, IoU/F1, thickness band, junction connectivity, stroke-end gaps,
  widths; ``AssessConfig``.
- ``dlt`` (normalised DLT), ``markers`` (ArUco + crosses), ``refine`` (ECC), ``ga`` (thesis GA),
  ``synthetic`` (camera views with a known homography), ``bench`` (``robodraw bench`` figures).
"""
