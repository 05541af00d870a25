# Hand-made correctors' settings tuned on the validation split (benchmarks/tune_correctors.py;
# DrawTrain-v0, split=val, 30 episodes from seed 5000), per preliminary depth.
proportional:
  calibrated:
    gain: 0.6
    gap_margin_px: 0.0
    val_mean_f1: 0.7672
    val_median_executions: 2.0
    val_success: 0.8666666666666667
  fixed:
    gain: 1.0
    gap_margin_px: 0.0
    val_mean_f1: 0.7323
    val_median_executions: 2.0
    val_success: 0.8666666666666667
rule:
  calibrated:
    dl_step_px: 6.0
    dz_step_mm: -0.3
    val_mean_f1: 0.7328
    val_median_executions: 3.0
    val_success: 0.8666666666666667
  fixed:
    dl_step_px: 6.0
    dz_step_mm: -0.6
    val_mean_f1: 0.7521
    val_median_executions: 5.0
    val_success: 0.9
