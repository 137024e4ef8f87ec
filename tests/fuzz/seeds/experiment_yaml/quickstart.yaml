# The README's main job: a reduced synthetic Table II on the paper's design
# (letter A, flir8-like rig, 2 subjects, three of the five detectors, the
# paper's two methods) that finishes in a few minutes on 2 cores.
# `handbench quickstart` runs this file (it is compiled into the binary);
# `handbench run experiments/configs/quickstart.yaml` runs the copy on disk.
# The full design is experiments/configs/paper_table2.yaml. The synthetic world
# is the realistic one (the defaults: each subject moves with a varied copy of
# the model, and the detectors label skin surfaces, swap fingers for 0.25 s and
# give confidences as measured on real detections; docs/synthetic.md);
# `anatomy_variation: false` under data and `world: ideal` on each detector
# give the ideal world, in which the methods fit their own model's world.
name: quickstart
seed: 7
data:
  source: synthetic
  subjects: 2
  trials_per_subject: 1
  tasks: [A]
  duration_s: 10
  rig: flir8
  fps_hz: 30
detectors:
  - {name: rtm_hand5, plugin: synthetic_error, preset: rtm_hand5}
  - {name: freihand, plugin: synthetic_error, preset: freihand}
  - {name: hrnet_onehand10k, plugin: synthetic_error, preset: hrnet_onehand10k}
methods:
  - {name: two_stage, plugin: two_stage}
  - {name: end_to_end, plugin: end_to_end, trajectory: bspline}
metrics:
  gc_thresholds_px: [5, 10]
  confidence_threshold: 0.5
compare:
  baseline: two_stage
  tests: [paired_t, wilcoxon]
