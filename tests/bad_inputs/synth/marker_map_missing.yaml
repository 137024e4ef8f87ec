name: bad
seed: 1
data: {source: synthetic, subjects: 1, trials_per_subject: 1, tasks: [A], duration_s: 0.2, rig: flir8, fps_hz: 30}
detectors:
  - {name: d, plugin: synthetic_error, preset: rtm_hand5}
methods:
  - {name: m, plugin: dlt}
marker_map: no_such.map.yaml
