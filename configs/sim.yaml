# Simulated executor (robodraw_env.sim.config.SimConfig): load with
#   robodraw_env.sim.config.load_sim_config("configs/sim.yaml")
# or robodraw_core.configio.load_config(SimConfig, "configs/sim.yaml") (top-level keys = SimConfig's;
# a file with everything under one "sim:" key is accepted by load_sim_config too).
# Units: mm, s, g, N. Defaults reproduce the thesis's failures (chapter 5): at z = 0 the trace
# breaks on uneven paper; lines reach ~1.2-2.1 mm between z = -0.9 and -1.8 mm (Fig 4.14);
# the tip stops short of stroke ends by 0.6 mm + 0.48 mm per mm of depth (offset effect, Fig 5.3),
# fitted with the rest of the friction to the thesis's three case studies (README, docs/fits/).
render_camera: true        # false = fast training: ink in the reference frame, H_true = I
canvas_px_per_mm: null     # ink canvas resolution; null = the plan's px_per_mm
supersample: 2             # draw ink this many times finer, area-average (anti-aliasing)
brush:
  feed_mm_s: 20.0          # holder speed along the path
  feed_px_s: 0.0           # > 0: speed in drawing pixels/s instead (a robot streaming points at a fixed rate)
  accel_mm_s2: 100.0       # acceleration limit: ramps at stroke ends, slower in bends (0: constant feed)
  mass_g: 3.0              # effective moving mass of the bristle tip
  stiffness_N_m: 20.0      # lateral bristle stiffness k (spring holder -> tip)
  damping_Ns_m: 0.05       # internal bristle damping c (settling time c/k = 21 ms)
  # friction_coeff, normal_stiffness_N_mm, preload_N, drag_Ns_m_per_mm: fitted jointly to the
  # thesis's three case studies (benchmarks/fit_thesis_cases.py, docs/fits/tuft_thesis_cases.json)
  friction_coeff: 0.35303  # paper friction mu on the tip
  normal_stiffness_N_mm: 0.02732  # normal force per mm of depth (k_n)
  preload_N: 0.03395       # hair tips' contact force at first touch (N0)
  # friction = mu (N0 + k_n p) while touching (p = depth below the local paper surface)
  drag_Ns_m_per_mm: 0.57699  # viscous paper drag per mm of depth (c_v): lag grows with speed
  # end offset = mu (N0 + k_n p) / k = 0.60 mm + 0.48 mm per mm of depth; steady lag adds c_v p v / k
  touch_mm: 0.05           # hair tips reach this far below z = 0: a hairline on flat paper
  dwell_s: 0.15            # the holder waits, pressed, at a stroke end before lifting (0: lift at once)
  approach_mm: 0.8         # pen-down ramp: the brush arrives this high above the surface ...
  descent_mm: 4.0          # ... and reaches its z this far into the stroke (0: plunge)
  width_tip_mm: 0.3        # line width at first contact
  width_per_mm: 0.9        # width growth per mm of depth (Fig 4.14 slope)
  width_max_mm: 5.0        # the tuft's full belly
  drag_elongation: 0.35    # footprint stretch along the drag direction, per mm of lag
  tuft_aspect: 1.0         # >1: a flat tuft, its long axis along the brush z-rotation
  ink_density: 0.95        # darkness of a full-coverage footprint
  bleed_mm: 0.05           # ink spreading into the paper (added to the width)
  segments: 3              # tuft: bristle nodes (root = free bristle, then the belly, the tip)
  root_compliance: 0.6     # share of the lateral compliance in the free bristle (a cantilever)
  contact_span_mm: 1.2     # depth at which the belly node lays down on the paper
  bend_max_mm: 3.7         # the free bristle cannot bend back further (0: no limit)
  lean_mm_per_mm: 0.25     # pressed hairs splay this far off the ferrule axis per mm of depth
  lean_dir_rad: 1.5708     # splay direction (drawn per episode when randomised)
  engine: tuft             # tuft (pymunk chain, default) | fast (surrogate, training) | pymunk (one-body reference)
  surrogate_friction_x: 1.15   # fast engine's constants, fitted to the tuft (robodraw_env/sim/surrogate.py)
  surrogate_elongation: 0.13
  step_mm: 0.3             # integration spacing along the path (dt = step / feed)
  pymunk_dt_s: 0.0005      # pymunk engine's sub-step
paper:
  height_std_mm: 0.3       # RMS unevenness of board + sheet (z = 0 touches the mean)
  sheet_std_mm: 0.08       # part of it that is new on every fresh sheet
  correlation_mm: 14.0     # lateral scale of the waviness
  tilt_mm_per_100mm: 0.1   # random planar tilt of the board
  grid_mm: 2.0             # height-field grid (bilinear in between)
  albedo: 0.93             # paper reflectance
  texture_std: 0.015       # paper grain (relative)
  margin_mm: 25.0          # sheet margin around the drawing (marks live here)
  marks: both              # both | crosses | aruco | none (registration marks printed)
camera:
  width_px: 768            # Sony EVI-D30 class sensor
  height_px: 576
  tilt_deg: 30.0           # optical axis from the sheet normal (thesis "roughly 30 degrees")
  yaw_deg: 0.0
  roll_deg: 0.0
  fill: 0.94               # sheet width as a fraction of the image (zoom)
  blur_sigma_px: 0.7       # lens/defocus blur
  noise_std: 2.5           # sensor noise, grey levels
  light_gradient: 0.2      # brightness ramp across the frame (relative)
  vignetting: 0.15         # radial fall-off at the corners (relative)
  exposure: 235.0          # grey level of a white (albedo 1) sheet
  background: 45.0         # the table around the sheet
  k1: 0.0                  # radial distortion (H_true then ignores it)
  color: false             # RGB instead of grey
randomize:                 # per-episode domain randomisation (log-uniform +-rel)
  enabled: true
  library: all             # brushes/papers drawn from: train | val | test | all | none (robodraw_env/sim/library.py)
  lean_rel: 0.5
  stiffness_rel: 0.15
  damping_rel: 0.2
  friction_rel: 0.15
  width_rel: 0.08
  ink_rel: 0.04
  feed_rel: 0.1
  paper_height_rel: 0.3
  camera_tilt_deg: 4.0     # absolute +- spreads of the camera pose
  camera_yaw_deg: 3.0
  camera_roll_deg: 2.0
  camera_shift_frac: 0.02
  light_rel: 0.5
