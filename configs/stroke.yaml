# GA full-stroke generation (thesis chapter 6) and pen/InkML input (§2.2, §7.3).
# Load with planners.stroke_config.load_stroke_config(path) / planners.inkml.load_ink_config(path).
stroke:
  template: circular_spray      # circular_spray | water_drop | water_drop_spray (Fig 6.13/6.15/6.19)
  n_templates: 50               # thesis: 50 sizes from 2x2 to 100x100 px
  min_template_px: 2.0
  max_template_px: 100.0
  fit_library: true             # spread the 50 sizes over the widths this stroke needs (false: thesis 2..100)
  pres_min: 1                   # pressure levels [1, 50]
  pres_max: 50
  n_pressure: 20                # pressure genes P_i
  regions: [0.35, 0.65, 0.85]   # inner / outer / skin areas relative to the stroke (§6.4 item 5)
  weights: [3.0, 1.0, 1.0, 3.0, 1.0]
  n_ind: 60
  n_gen: 151
  p_s: 0.7                      # 42 new individuals per generation
  p_c: 0.7
  mutation: 0.7                 # p_m = 0.7 / l_bit
  n_crossover_points: 2
  selective_pressure: 2.0
  n_curve_points: 200
  curve: catmull_rom            # catmull_rom (piecewise cubic Bezier through the points) | bezier (global, thesis)
  cp_spacing_px: 2.0            # "inv": candidate points along a group (thesis 3 px)
  n_groups: 0                   # 0: from the stroke's length and width (thesis drew 10-23 by hand)
  max_groups: 23
  lateral: 0.6                  # interior group half-length / local half-width
  end_reach: 2.0                # end groups reach this many tip half-widths inward
  excursion_min: 0.6            # visit skeleton side branches (a turn's shoulder) longer than this x half-width; 0: never
  seed_fraction: 0.5            # share of the initial population seeded from skeleton + distance transform
  ls_pressure: true             # seed pressure by least squares along the whole seed curve
  polish_pressure: true         # after the GA: per-point pressure from the width along its trajectory, where better
  fallback: true                # plan_stroke: plan by the skeleton walk (false: the from-scratch GA alone; docs/thesis-errata.md §9)
  scratch_ga: false             # plan_stroke: also run the GA from scratch, keep it where better (~13 s/stroke; won 0/24 report strokes)
  refine_walk: true             # plan_stroke: refine the skeleton walk by the GA started from it (never below it)
  walk_ga_knots: 12             # ... knots along the walk, each with a lateral and a pressure offset gene
  walk_ga_lateral_px: 2.0       # ... lateral offsets within ±this
  walk_ga_pressure_levels: 4.0  # ... pressure offsets within ±this many levels
  walk_ga_end_step_px: 1.0      # ... each end may run on by 0-7 steps of this
  walk_ga_n_ind: 30
  walk_ga_n_gen: 30
  ga_max_side_px: 128           # GA renders the stroke at most this large
  refine_rounds: 30             # greedy local search after the GA (0: plain GA)
  refine_max_side_px: 512
  px_per_mm: 3.3333333333       # 0.3 mm per px (thesis case 1)
  tip_width_mm: 0.2             # footprint width when the brush just touches (sim brush: configs/calibration/sim_default.json)
  width_per_mm_depth: 1.15      # width gained per mm pressed: z = -(width - tip) / gain (sim brush, linear fit of z = -0.3 … -1.8 mm)
  max_depth_mm: 15.0

ink:
  px_per_mm: 3.3333333333       # plan pixels per recorded mm
  margin_mm: 5.0                # blank border around the drawing's bounding box
  mm_per_pressure_unit: 1.0     # §7.3: 1 pressure unit -> 1 mm
  pressure_unit: 0.0            # raw F value that is one unit; 0: the channel's declared max (InkML), 1 (CSV)
  z_touch_mm: 0.0
  max_depth_mm: 5.0
  resample_ms: 5.0              # tablet rate (§2.2); 0 keeps the samples
  default_period_ms: 5.0        # sample period when there is no T channel
  default_units: mm             # units of X/Y when the file does not say
  flip_y: false
  pen_up_pressure: 0.0          # samples at or below this pressure are pen-up (-1: keep all)
  min_points: 2
