board:
  type: checkerboard
  squares_x: 3
  squares_y: 3
  square_m: 0.05
corners: corners.vnl
cameras:
  - {name: a, image_size: [640, 480]}
  - {name: b, image_size: [640, 480], glob: "b*.png"}
detection:
  every_nth_frame: 1
  min_corners: 4
solve:
  lens_model: OPENCV8
  min_views: 5
