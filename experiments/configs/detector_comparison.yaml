# A detector comparison (docs/reports.md "Comparisons along any factor"): the
# five synthetic detector error models after the paper's Table I compared
# against rtm_hand5 (the paper's best), under the two-stage pipeline and the
# end-to-end fit, on the data of experiments/configs/paper_table2.yaml (same
# seed and data block: the same trials, so the two runs' files share trial data
# and `handbench compare` can pair them). The table has the detectors' own 2D
# errors against the projected ground truth beside the 3D metrics, so a reader
# sees how much of a detector's 2D advantage survives each reconstruction.
# Run:    handbench run experiments/configs/detector_comparison.yaml -o detector_comparison -j 2
# Report: handbench report detector_comparison/results.h5 -o results/published/detector_comparison
name: detector_comparison
seed: 7
data:
  source: synthetic
  subjects: 4
  trials_per_subject: 2
  tasks: [A]
  duration_s: 10
  rig: flir8
  fps_hz: 30
detectors:
  - {name: rtm_hand5, plugin: synthetic_error, preset: rtm_hand5}
  - {name: rtm_coco, plugin: synthetic_error, preset: rtm_coco}
  - {name: freihand, plugin: synthetic_error, preset: freihand}
  - {name: hrnet_onehand10k, plugin: synthetic_error, preset: hrnet_onehand10k}
  - {name: halpe, plugin: synthetic_error, preset: halpe}
methods:
  - {name: two_stage, plugin: two_stage}
  - {name: end_to_end, plugin: end_to_end, trajectory: bspline}
metrics:
  gc_thresholds_px: [5, 10]
  confidence_threshold: 0.5
compare:
  factor: detector
  baseline: rtm_hand5
  tests: [paired_t, wilcoxon]
  correction: holm
  metrics: [det_epe_px, det_pck_5px, det_auc_30px, pixel_mpjpe_mm, gc_10px, true_mpjpe_hand_mm]
