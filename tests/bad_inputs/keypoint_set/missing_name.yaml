keypoints: [a, b]
