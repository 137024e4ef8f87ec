name: k
keypoints: [a, '']
