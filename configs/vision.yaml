# Vision defaults: rectification (thesis ch. 4) and assessment (§4.4, §5.2).
# Load with robodraw_core.configio.load_config(RectifyConfig, path, "rectify") / (AssessConfig, path, "assess").
rectify:
  method: auto            # auto (markers, else sheet edges) | dlt | edges | ecc | ga
  objective: symmetric    # symmetric (O_r + R_o) | thesis (Eqn 4.3, O_r alone)
  use_markers: true
  ink_stroke_px: 24.0     # larger than the widest stroke, for the paper-level estimate
  ecc_content: auto       # auto (marks when found, else drawing) | marks | drawing | both
  ecc_levels: 5           # pyramid levels on the drawing
  ecc_marks_levels: 2     # pyramid levels on the thin registration crosses
  ecc_marks_aruco: false  # ArUco squares in the marks template too
  ecc_marks_paper_px: 10.0  # paper-level kernel for ECC on the marks (just wider than the crosses)
  ecc_marks_global: false   # false: ECC per cross + DLT; true: one homography ECC on all marks
  ecc_cross_passes: 2
  ecc_iterations: 40
  ecc_eps: 1.0e-5
  ecc_gauss_size: 1
  ecc_template_blur: 1.2
  ecc_width_match_px: 0.75  # drawing ECC: re-align to a template of the execution's width
  edges:                  # plain sheets: the sheet's edges near the rough corners
    search_px: 45.0       # first pass: ± across each rough side
    refine_px: 6.0        # second pass: ± across each fitted line
    step_px: 3.0          # profile spacing along a side
    end_margin: 0.07      # side fraction skipped at each end (the neighbouring edge)
    min_contrast: 5.0     # grey levels per px at the step (a light table is weak)
    min_coverage: 0.6     # refuse a side whose inliers span less of it (cut off, covered)
    min_inlier_fraction: 0.5
    max_residual_px: 0.6  # refuse bent edges (an uncorrected lens, a curled sheet)
    max_corner_sigma_px: 0.5
    polarity: auto        # auto | dark_table | light_table
  edge_ink_levels: 1      # then a translation ECC on the drawing (0: edges alone)
  edge_trust_sigma: 1.0   # ... that may move a sheet corner by at most this many sigma
  edge_trust_min_px: 0.02 #     (and at least this far)
  edge_disagree_px: 1.0   # report the drawing disagreeing with the edges beyond this
  ga:                     # thesis Result 1 (580x580)
    d_r: 0.5
    d_min: -20.0
    d_max: 20.0
    n_ind: 60
    n_gen: 80
    prs: 2.0
    p_s: 0.9
    p_c: 0.7
    mutation_scale: 0.7   # p_m = 0.7 / l_bit
    seed_start: true
    max_points: 8000      # ink pixels sampled per image (fixed subsample)
    gray_code: true       # Gray-coded genes (Sheffield bs2rv option)
    first_runs: 2         # independent thesis runs, the best continues (1 = the thesis)
    extra_stages: 4       # finer GA runs around the best (0, first_runs 1, gray_code false = the thesis exactly)
    stage_shrink: 2.5
assess:
  thickness_threshold: 0.3   # press more while O_r/R_o < 0.3 (docs/thesis-errata.md §1)
  thickness_upper: 3.0       # accept only while O_r/R_o <= 3
  min_iou: 0.4
  thickness_deadband: 0.05   # too thin only when R_o > 5 % of the original's ink
  thick_min_excess: 0.5      # too thick only when O_r > 50 % of the original's ink
  require_ends_covered: false
  junction_disc_scale: 1.0
  junction_disc_min_px: 3.0
  check_all_arms: true
  arm_margin_px: 2.0
  end_tolerance_px: 1.5
