name: bad
seed: 99999999999999999999999
data: {source: synthetic, subjects: 1, trials_per_subject: 1, tasks: [A], duration_s: 1, rig: flir8, fps_hz: 30}
detectors:
  - {name: d, plugin: synthetic_error, preset: rtm_hand5}
methods:
  - {name: m, plugin: dlt}
