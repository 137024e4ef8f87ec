name: dup
keypoints: [a, b, a]
