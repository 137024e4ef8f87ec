# The paper's Table II design (experiments/configs/paper_table2.yaml) with
# MyoSuite's MyoArm as the synthetic generator: the subjects move with an
# independently built arm and hand (MoBL-derived joint centres, axes, couplings
# and segment proportions), the methods fit models/arm_hand_right.xml, so that
# no method fits the model that generated its data (docs/synthetic.md "A
# different model as generator"). MyoArm is not in this repository: it is read
# from ../shared/data/myo_sim (next to the checkout); without it the config
# parses and its tasks fail when they run.
# The rest of the synthetic world is the realistic one (the defaults), with the
# generator's per-subject anatomy variation on MyoArm's hand hinges.
# Run:    handbench run experiments/configs/paper_table2_myoarm.yaml -o paper_table2_myoarm -j 2
# Report: handbench report paper_table2_myoarm/results.h5 -o results/published/paper_table2_myoarm
name: paper_table2_myoarm
seed: 7
data:
  source: synthetic
  subjects: 4
  trials_per_subject: 2
  tasks: [A]
  duration_s: 10
  rig: flir8
  fps_hz: 30
  generator: ../../../shared/data/myo_sim/arm/myoarm.xml
  generator_map: generators/myoarm.map.yaml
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
  baseline: two_stage
  tests: [paired_t, wilcoxon]
