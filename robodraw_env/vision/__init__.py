"""Vision: homography estimation, rectification of the camera view, assessment vs the original.

Knows nothing of the sim, the env, torch or Stable-Baselines3 (`docs/architecture.md`; the
rule is checked by `tests/test_architecture.py`).

- ``rectify.rectify`` / ``warp_to_reference``: camera image → reference frame (markers;
  else the sheet's edges, then a bounded ink refinement; or ECC / the thesis's GA from rough
  corners), with a residual, a confidence and a refusal when untrustworthy; ``RectifyConfig``.
- ``sheet_edges``: the sheet's corners from its four edges (robust line fits), its outline.
- ``lens``: the radial lens model, ChArUco lens calibration, undistortion of captures.
- ``binarize.ink_mask``: ink under uneven lighting.
- ``assess.assess``: O_r, R_o, IoU/F1, thickness band, junction connectivity, stroke-end gaps,
  widths; ``AssessConfig``.
- ``dlt`` (normalised DLT), ``markers`` (ArUco + crosses), ``refine`` (ECC), ``ga`` (thesis GA),
  ``synthetic_views`` (camera views with a known homography), ``bench`` (``robodraw bench`` figures).
"""
