# Hardware profile of one robot (hardware.profile.HardwareProfile).
# Numbers follow the thesis platform (chapter 2): x-y-z stage with z rotation (A) and pitch (B),
# drawing area up to 800 x 700 mm, z travel 150 mm, limit switches on all axes, camera ~30 deg
# from the sheet. Machine units: mm (X, Y, Z), degrees (A, B), feeds mm/min.
# Use:  robodraw run drawing.png --backend hardware --hardware-profile configs/hardware/example.yaml
name: thesis-5-axis

serial:
  port: /dev/ttyUSB0        # the controller's serial device (grbl 1.1 / grblHAL)
  baud: 115200
  axes: XYZAB               # the robot's axes as $I's [AXS:] names them; a controller lacking
                            #   one is refused on connect (a 3-axis build: XYZ, and plans that
                            #   rotate/pitch the brush are refused before anything moves)
  work_offsets: g53         # g53: every move in machine coordinates (offsets ignored);
                            # require_zero: refuse while G54-G59/G92 offsets are active;
                            # clear: zero the active offset (G10 L2, EEPROM) and G92 first
  connect_timeout_s: 2.0    # wait for the banner / a status report after opening the port
  reply_timeout_s: 10.0     # how long the controller may answer neither a line nor '?' before
                            #   the port counts as lost (a busy controller still answers '?';
                            #   waiting for motion has its own limit from the program's length)
  hold_timeout_s: 600.0     # how long a feed hold may last before the execution is stopped
  home_timeout_s: 120.0     # how long $H may take
  home_on_connect: false    # run $H (home on the limit switches) when the port is first opened
  streaming: ack            # ack: one line in flight, stops exactly at a refused line;
                            # buffered: GRBL character counting, the controller plans through
                            #   polyline vertices instead of stopping at each (smoother strokes)
  rx_buffer_bytes: 128      # the controller's receive buffer (GRBL: 128), buffered mode only

sheet:
  origin_x_mm: 100.0        # machine X of the drawing's top-left corner (image pixel (0, 0))
  origin_y_mm: 600.0        # machine Y of the drawing's top-left corner
  flip_y: true              # machine +Y points up the sheet (image y points down)
  margin_mm: 25.0           # paper margin around the drawing carrying the registration marks
  marks: both               # both | aruco | crosses: marks printed on the sheet

motion:
  pen_down_z_mm: 0.0        # machine Z where the brush tip touches the paper (plan z = 0)
  pen_up_z_mm: 5.0          # travel height between strokes
  travel_feed_mm_min: 6000.0
  draw_feed_mm_min: 1500.0
  plunge_feed_mm_min: 300.0
  simplify_tol_px: 0.25     # Douglas-Peucker tolerance on the stroke polylines (image px)
  decimals: 3               # digits of every coordinate (x/y accuracy is +-0.001 mm)
  park_x_mm: 750.0          # where the brush waits, at pen-up height, while the camera looks
  park_y_mm: 680.0          #   (null for both: stay over the last stroke's end)

safety:                      # the envelope: no command outside it is ever sent
  x: {min: 0.0, max: 800.0}     # drawing area 0.8 m
  y: {min: 0.0, max: 700.0}     # ... by 0.7 m
  z: {min: -4.0, max: 145.0}    # z travel 0.15 m above the lowest safe point
  a: {min: -180.0, max: 180.0}  # brush rotation about Z, deg
  b: {min: -45.0, max: 45.0}    # brush pitch, deg
  max_feed_xy_mm_min: 8000.0    # highest feed on a move in X/Y
  max_feed_z_mm_min: 1000.0     # highest feed on a Z-only move (plunge)
  max_depth_mm: 3.0             # deepest press below the paper (thesis case 1 reached 1.8 mm)

camera:
  kind: opencv              # opencv (device index or URL) | folder (replay recorded frames)
  source: "0"               # "0" = first camera; "rtsp://..."; or a folder for kind: folder
  width: 0                  # requested frame size, 0 = camera default
  height: 0
  warmup_frames: 3          # frames dropped before the kept one (auto-exposure, stale buffer)
  settle_s: 0.5             # wait after parking before the picture

lift_after_estop: true      # after an e-stop: hold until stopped, reset (position kept) and raise
                            #   the brush to pen-up; never unlocks an alarm that lost position
twin_brush: ""              # the brush twin fitted to this robot's brush; robodraw calibrate --fit-tuft
                            #   --backend hardware --hardware-profile THIS sets it (relative to this file)
log_dir: ""                 # set (e.g. runs/robot-wire) to keep each execution's program (.nc)
                            # and a timed serial transcript (.serial.jsonl); "" = off
