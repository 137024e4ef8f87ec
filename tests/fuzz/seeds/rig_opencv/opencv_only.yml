%YAML:1.0
---
# As cv::calibrateCamera users save it: no lens_model/intrinsics, so the
# model follows from the number of distortion coefficients (5 -> OPENCV5).
cameras:
   - name: left
     image_width: 640
     image_height: 480
     camera_matrix: !!opencv-matrix
        rows: 3
        cols: 3
        dt: d
        data: [ 500., 0., 319.5, 0., 505., 239.5, 0., 0., 1. ]
     distortion_coefficients: !!opencv-matrix
        rows: 1
        cols: 5
        dt: d
        data: [ -0.1, 0.01, 0.001, -0.002, 0.0005 ]
     rvec: [ 0., 0., 0. ]
     tvec: [ 0., 0., 0. ]
   - name: right
     image_width: 640
     image_height: 480
     camera_matrix: !!opencv-matrix
        rows: 3
        cols: 3
        dt: d
        data: [ 502., 0., 320.5, 0., 503., 240., 0., 0., 1. ]
     rvec: !!opencv-matrix
        rows: 3
        cols: 1
        dt: d
        data: [ 0., -0.2, 0. ]
     tvec: !!opencv-matrix
        rows: 3
        cols: 1
        dt: d
        data: [ -0.3, 0., 0.02 ]
