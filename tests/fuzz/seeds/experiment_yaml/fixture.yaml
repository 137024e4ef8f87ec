# A small recordings experiment on the fixture (make_fixture.py): 3 cameras,
# 4 frames, one trial, detections as OpenPose JSON and as CSV. Run it with
#   handbench run tests/data/recordings/fixture.yaml -o /tmp/fixture_out
name: recordings_fixture
seed: 3
data:
  source: recordings
  path: .                      # relative to this file
  trials: [trial1]
  rig_file: calibration.toml   # relative to the trial directory
  keypoints: keypoints.yaml    # relative to this file
  fps_hz: 30
detectors:
  - {name: openpose, plugin: precomputed, format: openpose_json, path: "pose/{camera}_json",
     file_keypoints: [neck, head, rwrist, lwrist, hip, nose]}
  - {name: csv, plugin: precomputed, format: csv, path: detections.csv,
     file_keypoints: [neck, head, rwrist, lwrist, hip, nose]}
methods:
  - {name: dlt, plugin: dlt}
  - {name: robust, plugin: robust_triangulation}
metrics: {gc_thresholds_px: [1, 5]}
