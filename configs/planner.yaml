# robodraw planner defaults: raster → strokes (thesis ch. 3) → order → exports.
# Every key is checked: an unknown key or a value out of range is an error naming it.

image:
  px_per_mm: 3.3333333   # thesis case 1: 0.3 mm per pixel (580 px = 17.4 cm)
  threshold: otsu        # or a gray level 0..254 (ink is darker or equal)
  polarity: auto         # auto | dark_on_light | light_on_dark (auto inverts white-on-black)

extract:
  theta_thre_deg: 45.0   # reconnection threshold (thesis: 10; 45 recovers the most strokes whole
                         # on the tune split; docs/thesis-errata.md §6)
  repeat_pairing: true
  min_speck_px: 6
  speck_width_frac: 0.25
  max_hole_px: 6
  hole_width_frac: 0.5
  spur_factor: 1.0       # prune end branches shorter than this × the local line width
  spur_mic_factor: 2.5   # ... or whose ink ends within this × the branch's MIC radius
  corner_stub_factor: 2.0      # corner inside one stroke: a stub shorter than this × width is a tick
  hook_deflection_deg: 110.0   # a hook folds back by at least this much ...
  hook_stub_factor: 3.5        # ... and its tip stub is shorter than this × width
  overhang_min_factor: 0.55    # an end arm whose ink runs this × width past the node that continues another arm
  overhang_deg: 40.0           # ... within this angle, at a corner: an overhang (a junction)
  overhang_turn_factor: 0.5    # ... at a 横折-like corner too, if it runs this × width on, straight and
  overhang_turn_deg: 20.0      # ... within this angle,
  overhang_turn_bulge: 1.3     # ... no wider than this × the arms (a brush's shoulder is a bulge)
  overhang_blob_tip: 0.85      # in a brush drawing, an end arm whose skeleton stops in ink this × the half width from the edge: a blob, no overhang
  tail_stub_factor: 3.0        # a free arm shorter than this × width left unpaired at a junction: the exit tail
  tail_stub_deg: 135.0         # ... of the unpaired stroke end a pen arrives along, deflecting less than this
  corner_split_deg: 60.0       # a bend this sharp that no pen path of the order rules makes: two strokes
  corner_cross_factor: 0.45    # ... or one it could make, where ink runs this × width past the corner along both arms
  corner_run_factor: 0.15      # ... or, in a drawing of one line width, where ink runs this × width past the corner along one arm
  corner_run_bulge: 1.5        # ... no wider than this × the arms
  corner_run_spread: 0.25      # ... (one width: the 10-90% spread of the line's half width under this × its median)
  corner_window_factor: 2.0    # ... measured between chords of this × width
  corner_hook_factor: 4.0      # a bend this × width from a free end is a hook or tick: kept
  corner_hook_ratio: 0.7       # ... as is a short arm flicked up (< this × the other arm)
  corner_hook_rise_deg: 6.0    # a bend no pen path makes is a 竖钩's hook where an arm leaves an upright one leftwards rising this much
  corner_split_down_right: true  # a box's bottom-left corner (down, then level right): two strokes
  corner_split_down_deg: 15.0  # ... when the arm comes down within this of vertical (a 撇折 is one stroke)
  corner_split_down_in_deg: 30.0  # ... or leans in (down to the right) within this, as a box's left side does
  corner_split_level_deg: 38.0  # ... and the arm leaving right lies within this of level (a steeper 提 is a 竖提)
  corner_split_closed: true  # ... and both arms lead on to a corner or a junction (a box closes; 凵's 竖折 is one stroke)
  junction_split_factor: 1.5  # a junction region whose branch points group further apart than this × width: one junction per group
  mic_scale: 1.2         # erase skeleton inside mic_scale × MIC radius at junctions
  tangent_window_factor: 3.5   # Bezier tangent window: 3.5 line widths, clipped to [20, 40] px
  tangent_window_min_px: 20.0
  tangent_window_max_px: 40.0
  tangent_skip_factor: 0.0
  bezier_degree: 2             # least-squares quadratic Bezier (thesis §3.4)
  bezier_pin_ends: false
  centre_from_tangents: true
  join_unpaired_to_centre: true
  smooth_window: 5
  reconnect: true

order:
  ce_samples: 1000       # thesis: N = 1000
  ce_rho: 0.05           # thesis: rho = 0.05
  ce_alpha: 0.8          # thesis: alpha = 0.8
  ce_max_iter: 300
  ce_patience: 5
  ce_distance: squared   # Eqn 3.6 as printed; pen-up travel is always reported plain
  kicks_per_stroke: 16   # the best solver's budget: 16 x strokes kicks (a count, not a clock:
                         # deterministic; chosen on the tune instances, <= 1 s for 200 strokes)
  max_kicks: 100000
  time_budget_s: null    # optional wall-clock safety cap; null = none (results then never
                         # depend on machine load)
  max_stall_kicks: 3000
  stall_kicks_per_stroke: 8
  restarts_without_gain: 3
  neighbours: 24         # candidate list of the local search (nearest stroke ends)

gcode:
  pen_up_z_mm: 5.0
  pen_down_z_mm: 0.0     # z = 0 touches the paper; the plan's depths are added (negative = press)
  travel_feed_mm_min: 6000.0
  draw_feed_mm_min: 1500.0
  plunge_feed_mm_min: 300.0
  origin_x_mm: 0.0
  origin_y_mm: 0.0
  flip_y: true
  simplify_tol_px: 0.25
  decimals: 3
  max_x_mm: 800.0
  max_y_mm: 700.0
