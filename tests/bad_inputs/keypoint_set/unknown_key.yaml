name: k
keypoints: [a, b]
edgez: []
