name: k
keypoints: a
