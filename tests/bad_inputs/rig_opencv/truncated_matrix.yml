%YAML:1.0
---
cameras:
  - name: c1
    image_width: 640
    image_height: 480
    camera_matrix: !!opencv-matrix
      rows: 3
      cols: 3
      dt: d
