%YAML:1.0
---
cameras:
  - name: c1
    image_width: 640
    image_height: 480
    camera_matrix: !!opencv-matrix
      rows: 100000000
      cols: 100
      dt: d
      data: [ 500., 0., 319.5, 0., 500., 239.5, 0., 0., 1. ]
    distortion_coefficients: [ 0., 0., 0., 0., 1. ]
    rvec: [ 0.1, 0.2, 0.3 ]
    tvec: [ 0., 1., 2. ]
