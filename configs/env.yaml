# Defaults of robodraw_env.env_config.EnvConfig (robodraw/Draw-v0). Every key is checked on load.
corpus: synthetic          # synthetic | kanji | bundled | a path to an image or a directory of images
canvas_px: 580             # 580 x 580 px = 17.4 x 17.4 cm at 0.3 mm/px (thesis case 1)
line_width_px: 3             # generated drawings' line width: 3 px (0.9 mm) ...
line_width_px_max: 12        # ... to 12 px (3.6 mm), drawn per drawing (0: fixed)
split: all                   # all | train | val | test: drawings, brushes and papers (robodraw_env/splits.py)
j_max: 48                  # node slots (junctions + free ends); more are merged by proximity
node_overflow: merge       # merge | error
max_iterations: 10         # executions per episode (the thesis needed 7, 4 and 4)
dz_max_mm: 4.5             # action[0] = +-1 -> +-4.5 mm: any depth in [z_min, z_max] in one step
dl_max_px: 16.0            # action[1:] = +-1 -> +-16 px per node: the largest gap the sim makes
z_initial_mm: 0.0          # the preliminary scheme touches the paper (thesis case 1)
z_start: fixed             # fixed (z_initial_mm, thesis) | calibrated (brush width curve + target width, Fig 4.14)
z_min_mm: -4.0
z_max_mm: 0.5
max_elongation_px: 30.0
max_shortening_px: 0.0     # how far an end may be trimmed (DrawFaithful-v0: 10 px; the thesis never trims)
obs_size: 128
rectification: oracle_h    # oracle | oracle_h | vision
thickness_threshold: 0.3   # press more while O_r / R_o < 0.3 (docs/thesis-errata.md §1)
thickness_upper: 2.5       # ... and accept only while O_r / R_o <= 2.5
min_iou: 0.45
require_ends_covered: false  # thesis §5.2: thickness + junctions; ends are elongated but not required
render_camera: true
randomize: true
# --- the faithful task (robodraw/DrawFaithful-v0 sets acceptance: faithful, action: strokes)
acceptance: thesis           # thesis (§5.2: thickness + junctions) | faithful (per stroke and end, below)
action: junctions            # junctions (Δz, Δl per node) | strokes (+ per stroke: Δz and K lateral offsets)
stroke_metrics: true         # measure every stroke (info, compare); DrawTrain-v0 turns it off for speed
s_max: 40                    # stroke slots (action: strokes); more strokes keep only the global corrections
stations: 8                  # K lateral stations per stroke (bends weighted up: planners.types.station_coordinate)
dz_stroke_max_mm: 1.0        # per-stroke Δz per step
dz_stroke_range_mm: 2.0      # |per-stroke Δz| at most
lateral_max_mm: 3.5          # lateral offset change per step: the sim's worst station deviation (3.5 mm;
                             #   99 % are below 2.25 mm: the rule on 6 val episodes, strokes inked >= 95 %)
lateral_range_mm: 4.0        # |lateral offset| at most
faithful:
  end_short_mm: 1.0          # a free end reached within 1 mm of the target's tip ...
  end_over_mm: 1.0           # ... and not past it by more than 1 mm
  width_tolerance: 0.15      # each stroke's median width within ±15 % of the target's ...
  width_tolerance_mm: 0.3    # ... or one camera pixel (0.3 mm at 580 px), whichever is larger
  centreline_mm: 0.5         # 95th percentile of the centreline's deviation within 0.5 mm ...
  centreline_width_frac: 0.25  # ... or a quarter of the line width for wide lines
  min_coverage: 0.95         # a stroke inked along at least 95 % of its measurable length
  tolerance_mm: 0.3          # tolerant F1: ink matched within one camera pixel (BSDS-style)
# --- the brush twin (robodraw_env/rehearsal.py): the corrector rehearses on it before real executions
precompensate: 0             # twin executions before a real one (0: none; robodraw run --precompensate N)
rehearse: every              # first: before the first real execution only | every: before each one
twin: auto                   # auto (the robot profile's twin_brush, else fit) | fit (draw the tuft sheet,
                             #   fit it) | mean (the library's mean brush) | true (sim: the brush itself) | a brush YAML
reward:
  metric: f1
  w_overlap: 1.0
  w_junctions: 0.5
  w_ends: 0.25
  execution_cost: 0.05
  accept_bonus: 0.5
