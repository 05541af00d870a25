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
obs_size: 128
rectification: oracle_h    # oracle | oracle_h | vision
thickness_threshold: 0.3   # press more while O_r / R_o < 0.3 (docs/thesis-errata.md §1)
thickness_upper: 2.5       # ... and accept only while O_r / R_o <= 2.5
min_iou: 0.45
require_ends_covered: false  # thesis §5.2: thickness + junctions; ends are elongated but not required
render_camera: true
randomize: true
reward:
  metric: f1
  w_overlap: 1.0
  w_junctions: 0.5
  w_ends: 0.25
  execution_cost: 0.05
  accept_bonus: 0.5
